"""Independent reference for alpha = 1 models with Kelvin-Voigt rods (tau_f = 0) among Zener rods.

This module does **not** import :mod:`fraccrash`. Same hybrid model as :mod:`hybrid_ode` (x'' = -F - q,
x(0) = 0, v(0) = 1), where a rod with ``tau_f = 0`` obeys ``f = eps (y + tau_x y')``:

* in contact y = x - g, so its force is algebraic, f = eps (x - g + tau_x v); it separates when that
  reaches 0 from above;
* separated, f = 0 gives y' = -y / tau_x (the same free relaxation as a Zener rod);
* at re-contact (x - g - y crossing 0 upward) y' jumps from -y/tau_x to the block velocity v, so the
  force jumps from 0 to eps (y + tau_x v) > 0.

Zener rods (tau_f > 0) carry f as a state as in :mod:`hybrid_ode`. Friction: ``'after-approach'`` or
``'always'``; at v = 0 with friction acting the block is captured if |F| <= mu (the run ends there;
states are frozen), otherwise it slips along -F. Integrated piecewise with scipy's DOP853 at
rtol 1e-12, atol 1e-14, every mode change a terminal event.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

_IDLE, _CONTACT, _SEPARATED = 0, 1, 2


@dataclass
class KVSolution:
    events: list          # [(t, kind, rod index or None)]
    segments: list        # [(t0, t1, dense solution)]
    n_rods: int
    eps: np.ndarray
    tau_x: np.ndarray
    kv: np.ndarray
    gaps: np.ndarray
    modes: list           # per segment: rod status array

    def first(self, kind, rod=None):
        for t, k, i in self.events:
            if k == kind and (rod is None or i == rod):
                return t
        return None

    def state(self, t):
        """(x, v, forces (N, len(t))) at the times t (forces of KV rods from the algebraic law)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        N = self.n_rods
        x, v, f = np.empty(t.size), np.empty(t.size), np.zeros((N, t.size))
        ends = np.array([s[1] for s in self.segments])
        idx = np.clip(np.searchsorted(ends, t, side="left"), 0, len(self.segments) - 1)
        for k in np.unique(idx):
            m = idx == k
            t0, t1, sol = self.segments[k]
            z = sol(np.minimum(t[m], t1))
            x[m], v[m] = z[0], z[1]
            status = self.modes[k]
            for i in range(N):
                if status[i] != _CONTACT:
                    continue
                if self.kv[i]:
                    f[i, m] = self.eps[i] * (z[0] - self.gaps[i] + self.tau_x[i] * z[1])
                else:
                    f[i, m] = z[2 + i]
        return x, v, f


def _guarded(fun, t0, z0, direction):
    if abs(fun(t0, z0)) > 1e-14:
        g = fun
    else:
        start = -1.0 if direction > 0 else 1.0

        def g(t, z, _f=fun):
            return _f(t, z) / (t - t0) if t > t0 else start
    g.terminal = True
    g.direction = direction
    return g


def kv_reference(rods, mu, friction, t_end, rtol=1e-12, atol=1e-14, max_events=200) -> KVSolution:
    """Integrate the model; ``rods`` are dicts with eps, tau_x, tau_f (0 for Kelvin-Voigt) and gap."""
    if friction not in ("after-approach", "always"):
        raise ValueError("friction must be 'after-approach' or 'always'")
    N = len(rods)
    eps = np.array([float(r["eps"]) for r in rods])
    tx = np.array([float(r["tau_x"]) for r in rods])
    tf = np.array([float(r["tau_f"]) for r in rods])
    g = np.array([float(r["gap"]) for r in rods])
    kv = tf == 0.0
    status = np.full(N, _IDLE)
    z = np.zeros(2 + 2 * N)
    z[1] = 1.0
    t = 0.0
    events = []
    on = friction == "always"
    s = 1.0
    approach_done = False
    segments, modes = [], []
    for i in range(N):
        if g[i] <= 0.0:
            status[i] = _CONTACT
            events.append((0.0, "contact", i))

    def forces(z, st):
        f = np.zeros(N)
        for i in range(N):
            if st[i] == _CONTACT:
                f[i] = eps[i] * (z[0] - g[i] + tx[i] * z[1]) if kv[i] else z[2 + i]
        return f

    captured = False
    while t < t_end and not captured:
        st = status.copy()
        q = mu * s if on else 0.0

        def rhs(_t, z, st=st, q=q):
            dz = np.zeros_like(z)
            f = forces(z, st)
            dz[0] = z[1]
            dz[1] = -f.sum() - q
            for i in range(N):
                if st[i] == _CONTACT:
                    dz[2 + N + i] = z[1]
                    if not kv[i]:
                        dz[2 + i] = (eps[i] * (z[0] - g[i] + tx[i] * z[1]) - z[2 + i]) / tf[i]
                elif st[i] == _SEPARATED:
                    dz[2 + N + i] = -z[2 + N + i] / tx[i]
            return dz

        evs, what = [], []
        for i in range(N):
            if st[i] == _IDLE:
                evs.append(_guarded(lambda _t, z, i=i: z[0] - g[i], t, z, 1))
                what.append(("contact", i))
            elif st[i] == _CONTACT:
                evs.append(_guarded(lambda _t, z, i=i, st=st: forces(z, st)[i], t, z, -1))
                what.append(("separation", i))
            else:
                evs.append(_guarded(lambda _t, z, i=i: z[0] - g[i] - z[2 + N + i], t, z, 1))
                what.append(("recontact", i))
        evs.append(_guarded(lambda _t, z: z[1], t, z, -s))
        what.append(("stop", None))
        sol = solve_ivp(rhs, (t, t_end), z, method="DOP853", rtol=rtol, atol=atol, events=evs, dense_output=True)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        segments.append((t, float(sol.t[-1]), sol.sol))
        modes.append(st)
        if sol.status != 1:
            break
        k = min((k for k in range(len(evs)) if len(sol.t_events[k])), key=lambda k: sol.t_events[k][0])
        t = float(sol.t_events[k][0])
        z = np.array(sol.y_events[k][0])
        kind, i = what[k]
        if kind == "contact":
            status[i] = _CONTACT
            z[0] = g[i]
            z[2 + i] = 0.0
            z[2 + N + i] = 0.0
        elif kind == "separation":
            status[i] = _SEPARATED
            z[2 + i] = 0.0
            z[2 + N + i] = z[0] - g[i]
        elif kind == "recontact":
            status[i] = _CONTACT
            z[2 + N + i] = z[0] - g[i]
        else:
            z[1] = 0.0
            if not approach_done:
                approach_done = True
                events.append((t, "approach-end", None))
                on = True
            F = forces(z, status).sum()
            if abs(F) <= mu:
                events.append((t, "capture", None))
                captured = True
                frozen = z.copy()
                segments.append((t, t_end, lambda tt, z=frozen: np.repeat(z[:, None], np.size(tt), axis=1)))
                modes.append(status.copy())
                break
            s = -np.sign(F)
            continue
        events.append((t, kind, i))
        if len(events) > max_events:
            raise RuntimeError("too many events")
    return KVSolution(events, segments, N, eps, tx, kv, g, modes)
