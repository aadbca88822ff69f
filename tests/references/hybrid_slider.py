"""Independent alpha = 1 hybrid reference for rods with a plastic slider (issue 11).

Does **not** import :mod:`fraccrash` (nor the other reference modules): ground truth for the tests.

Model (dimensionless, unit mass, x(0) = 0, v(0) = 1): x'' = -sum f_i - q. Rod i is a standard Zener element
f + tau_f f' = eps (y_ve + tau_x y_ve') (tau_f > 0) in series with a slider (yield force fy, hardening H),
its compression y = x - g_i = y_ve + p, p >= 0 non-decreasing. Modes of a rod:

* idle: before its contact (x reaches the gap g, or t reaches engage_time; then g := x(T)), f = y_ve = p = 0;
* locked (in contact, p' = 0): y_ve = x - g - p, f' = (eps (y_ve + tau_x v) - f)/tau_f;
  -> slipping when f reaches fy + H p from below; -> separated when f reaches 0 from above;
* slipping: f = fy + H p; with f' = H p' and y_ve' = v - p' the law gives
  p' = (eps (y_ve + tau_x v) - f) / (tau_f H + eps tau_x); -> locked when that numerator falls to 0;
* separated: f = 0, y_ve' = -y_ve / tau_x; -> locked when x - g - p - y_ve rises through 0.

Coulomb friction q = mu sign(v) once active ('never', 'always', 'after-approach': from the first v = 0 on);
at v = 0 with friction active the block is captured if |F| <= mu (the run stops), otherwise it reverses.
The run also stops when every engaged rod is separated after the approach end.

Each smooth segment is integrated by scipy's solve_ivp (DOP853, rtol 1e-12, atol 1e-14) with terminal
event functions; the mode change is applied at the located root and the integration restarts. The work
integrals int f dx (per rod), int f dp (plastic) and int q dx are extra states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

IDLE, LOCKED, SLIP, SEP = 0, 1, 2, 3


@dataclass
class SliderRod:
    tau_x: float
    tau_f: float
    eps: float
    gap: float | None = 0.0
    engage_time: float | None = None
    fy: float = np.inf
    H: float = 0.0


@dataclass
class SliderSolution:
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    f: np.ndarray       # (N, nt)
    p: np.ndarray       # (N, nt)
    W: np.ndarray       # (N, nt) int f dx
    Wp: np.ndarray      # (N, nt) int f dp
    Wq: np.ndarray
    events: list        # (t, kind, rod)
    t_final: float


def solve(rods: list[SliderRod], mu: float = 0.0, active: str = "never", t_end: float = 0.3,
          t_eval: np.ndarray | None = None, rtol: float = 1e-12, atol: float = 1e-14) -> SliderSolution:
    N = len(rods)
    # state: x, v, f[N], y[N], p[N], W[N], Wp[N], Wq
    iX, iV, iF, iY, iP, iW, iWp, iWq = 0, 1, 2, 2 + N, 2 + 2 * N, 2 + 3 * N, 2 + 4 * N, 2 + 5 * N
    z = np.zeros(3 + 5 * N)
    z[iV] = 1.0
    mode = [IDLE] * N
    g = np.zeros(N)
    events = []
    fric_on = active == "always"
    s = 1.0
    approach_done = False
    t0 = 0.0
    for i, r in enumerate(rods):
        if (r.gap is not None and r.gap <= 0.0) or (r.engage_time is not None and r.engage_time <= 0.0):
            mode[i] = LOCKED
            events.append((0.0, "contact", i))
    segs = []

    def rhs(t, z):
        dz = np.zeros_like(z)
        v = z[iV]
        F = 0.0
        q = mu * s if fric_on else 0.0
        for i, r in enumerate(rods):
            f, y = z[iF + i], z[iY + i]
            if mode[i] == LOCKED:
                dz[iF + i] = (r.eps * (y + r.tau_x * v) - f) / r.tau_f
                dz[iY + i] = v
            elif mode[i] == SLIP:
                pd = (r.eps * (y + r.tau_x * v) - f) / (r.tau_f * r.H + r.eps * r.tau_x)
                dz[iP + i] = pd
                dz[iF + i] = r.H * pd
                dz[iY + i] = v - pd
                dz[iWp + i] = f * pd
            elif mode[i] == SEP:
                dz[iY + i] = -y / r.tau_x
            F += z[iF + i] if mode[i] in (LOCKED, SLIP) else 0.0
            dz[iW + i] = (z[iF + i] if mode[i] in (LOCKED, SLIP) else 0.0) * v
        dz[iX] = v
        dz[iV] = -F - q
        dz[iWq] = q * v
        return dz

    while t0 < t_end:
        evs = []
        tags = []
        for i, r in enumerate(rods):
            if mode[i] == IDLE:
                if r.gap is not None:
                    evs.append(lambda t, z, i=i: z[iX] - rods[i].gap)
                else:
                    evs.append(lambda t, z, i=i: t - rods[i].engage_time)
                tags.append(("contact", i, 1))
            elif mode[i] == LOCKED:
                if np.isfinite(r.fy):
                    evs.append(lambda t, z, i=i: z[iF + i] - rods[i].fy - rods[i].H * z[iP + i])
                    tags.append(("yield", i, 1))
                evs.append(lambda t, z, i=i: z[iF + i])
                tags.append(("separation", i, -1))
            elif mode[i] == SLIP:
                evs.append(lambda t, z, i=i: rods[i].eps * (z[iY + i] + rods[i].tau_x * z[iV]) - z[iF + i])
                tags.append(("yield-end", i, -1))
            else:
                evs.append(lambda t, z, i=i: z[iX] - g[i] - z[iP + i] - z[iY + i])
                tags.append(("recontact", i, 1))
        evs.append(lambda t, z: z[iV])
        tags.append(("stop", -1, -s))
        for e, tag in zip(evs, tags):
            e.terminal = True
            e.direction = tag[2]
        sol = solve_ivp(rhs, (t0, t_end), z, method="DOP853", rtol=rtol, atol=atol, events=evs, dense_output=True)
        hit = [(te[0], k) for k, te in enumerate(sol.t_events) if te.size and te[0] > t0]
        segs.append((t0, sol.t[-1], sol.sol, [m for m in mode], s, fric_on))
        if not hit:
            t0 = sol.t[-1]
            z = sol.y[:, -1]
            break
        te, k = min(hit)
        t0 = te
        z = sol.sol(te).copy()
        kind, i, _ = tags[k]
        done = False
        if kind == "contact":
            mode[i] = LOCKED
            g[i] = z[iX] if rods[i].gap is None else rods[i].gap
            z[iF + i] = z[iY + i] = z[iP + i] = 0.0
        elif kind == "yield":
            mode[i] = SLIP
        elif kind == "yield-end":
            mode[i] = LOCKED
        elif kind == "separation":
            mode[i] = SEP
            z[iF + i] = 0.0
        elif kind == "recontact":
            mode[i] = LOCKED
        else:
            z[iV] = 0.0
            F = sum(z[iF + j] for j in range(N) if mode[j] in (LOCKED, SLIP))
            if not approach_done and any(m != IDLE for m in mode):
                approach_done = True
                events.append((te, "approach-end", None))
                if active == "after-approach":
                    fric_on = True
            if fric_on and abs(F) <= mu:
                events.append((te, "capture", None))
                done = True
            else:
                s = -1.0 if F > 0 else 1.0
            kind = None
        if kind is not None:
            events.append((te, kind, i))
        engaged = [m for m in mode if m != IDLE]
        if approach_done and engaged and all(m == SEP for m in engaged) and not done:
            events.append((te, "impact-end", None))
            done = True
        if done:
            break
    t_final = t0
    if t_eval is None:
        t_eval = np.linspace(0.0, t_final, 201)
    out = np.zeros((z.size, t_eval.size))
    for j, t in enumerate(t_eval):
        for a, b, dense, *_ in segs:
            if a <= t <= b:
                out[:, j] = dense(t)
                break
        else:
            out[:, j] = z
    return SliderSolution(t=t_eval, x=out[iX], v=out[iV], f=out[iF:iF + N], p=out[iP:iP + N], W=out[iW:iW + N],
                          Wp=out[iWp:iWp + N], Wq=out[iWq], events=events, t_final=t_final)
