"""Scheme ``gl``: first-order Grünwald-Letnikov, consistent with the model of section 2.

The paper's discretisation (central differences for eq. (7), eq. (24)-(25) for every fractional
derivative, the linear part of each rod's compression differentiated exactly as in eq. (21)) with each
rod's memory and source term starting at its own contact instant t_c, contact located inside the step,
the unilateral contact solved as a complementarity problem at every step (separation, relaxation of a
free rod under its own law, re-contact) and the Coulomb law (14) taken implicitly.

Plastic sliders (``Rod.yield_force``, ``Rod.hardening``): y = y_ve + p with eq. (8) acting on y_ve; at each
step the locked trial force is returned onto the yield surface f = f_y + H p when it exceeds it (the slip
dp = (f_tr - f_y - H p)/(A + H) >= 0); yield and yield-end are located by linear interpolation of the yield
function f_tr - f_y - H p (yield inside the step, yield-end between step midpoints). The same order 1
(tested against an independent alpha = 1 hybrid reference with sliders, and against ``pt2`` for fractional
rods).

Order 1 in dt (events included): GL is first order and the events are located by linear interpolation.
Cost: O(n) per step (full history), O(n^2) per run.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model import Model
from . import _gl_kernel as K
from ._codes import FRICTION_CODES, STATUS, decode_events, rod_arrays, slider_arrays
from .base import RawTrajectory, Scheme, register_scheme

MAX_EVENTS = 4096


def run_gl_family(model: Model, dt: float, t_end: float, paper: bool) -> RawTrajectory:
    """Set up the kernel's arrays, run it and wrap its output (``paper``: the printed algorithm, which has no
    plastic slider)."""
    fy, hard = slider_arrays(model)
    sliders = bool(np.any(np.isfinite(fy)))
    if paper and sliders:
        name = model.rods[int(np.argmax(np.isfinite(fy)))].name
        raise InputError(f"{name}.yield_force", "the paper's printed algorithm has no plastic slider")
    nsteps = max(1, int(math.ceil(t_end / dt - 1e-9)))
    R = len(model.rods)
    alpha, tau_x, tau_f, eps, gap, eng = rod_arrays(model)
    n = nsteps + 2
    x, v, a, q = (np.zeros(n) for _ in range(4))
    f = np.zeros((R, n))
    pl = np.zeros((R, n))
    phase = np.zeros(n, dtype=np.int8)
    split = np.zeros(n, dtype=np.int8)
    ev_t = np.zeros(MAX_EVENTS)
    ev_kind = np.zeros(MAX_EVENTS, dtype=np.int64)
    ev_rod = np.zeros(MAX_EVENTS, dtype=np.int64)
    last, nev, status = K.run_gl(float(dt), nsteps, alpha, tau_x, tau_f, eps, gap, eng,
                                 float(model.friction.mu), FRICTION_CODES[model.friction.active], bool(paper),
                                 x, v, a, f, q, phase, ev_t, ev_kind, ev_rod, fy, hard, pl, split)
    m = last + 1
    events = decode_events(model, ev_t, ev_kind, ev_rod, nev)
    return RawTrajectory(t=np.arange(m) * dt, x=x[:m].copy(), v=v[:m].copy(), a=a[:m].copy(),
                         forces=f[:, :m].copy(), friction=q[:m].copy(), phase=phase[:m].copy(),
                         events=events, status=STATUS[status], plastic=pl[:, :m].copy() if sliders else None,
                         friction_switch=tuple(np.flatnonzero(split[:m]).tolist()))


@register_scheme
class GLScheme(Scheme):
    """First-order Grünwald-Letnikov, each rod's memory from its own contact (see module docstring)."""

    name = "gl"
    order = 1.0
    description = "first-order Grünwald-Letnikov, consistent memory per rod, events inside the step"
    energy_tolerance = 0.1  # first order: the residual of healthy runs is up to ~25 dt (2.3e-3 measured at dt = 1e-4)
    supports_slider = True

    def integrate(self, model: Model, dt: float, t_end: float) -> RawTrajectory:
        return run_gl_family(model, dt, t_end, paper=False)
