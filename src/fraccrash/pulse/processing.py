"""Pulse processing: time zero, zero offset, the SAE J211-1 CFC filter, integration to velocity and crush.

Rules, applied in this order by :func:`process` (all times in s, accelerations in m/s^2, SI throughout):

1. **Time zero = first contact.** The recording's own ``t = 0`` is taken as the first contact (T0) when
   it lies within the record: ISO/TS 13499 (ISO-MME), the NHTSA database and the CSV files this package
   writes all put T0 there. A record that starts after ``t = 0`` is taken to start at contact (its first
   sample is T0). ``t0=`` overrides both (the file time of first contact). T0 is snapped to the nearest
   sample, so the processed time axis is the file's grid shifted by at most half a step.
2. **Zero offset** (acceleration channels only). The mean of the pre-impact samples is subtracted: the
   samples of the channel's own offset interval when the file gives one (ISO-MME ``Start/End offset
   interval``), otherwise the last 10 ms before T0 (all pre-impact samples if there are fewer). A record
   without pre-impact samples is left as it is. A window that evidently holds part of the impact is an
   error (:func:`offset_window_drift`): over consecutive blocks of :data:`OFFSET_BLOCK_S` ending at the
   window's end, its largest and smallest block means differ by more than :data:`OFFSET_DRIFT_MAX` of
   the CFC 60 peak after T0 and by more than :data:`OFFSET_DRIFT_NOISE` standard errors of a block mean.
   A sensor's honest offset is flat, however large; a window of fewer than
   :data:`OFFSET_MIN_BLOCKS` blocks is not checked.
3. **CFC filter** (SAE J211-1 Appendix C, identical to ISO 6487 Annex A up to the design constant): the
   two-pole Butterworth low-pass difference equation

       Y[n] = a0 X[n] + a1 X[n-1] + a2 X[n-2] + b1 Y[n-1] + b2 Y[n-2]

   with, for sample period T,

       wd = 2 pi CFC 2.0775,   wa = sin(wd T/2) / cos(wd T/2),   D = 1 + sqrt(2) wa + wa^2,
       a0 = wa^2 / D,   a1 = 2 a0,   a2 = a0,   b1 = -2 (wa^2 - 1) / D,   b2 = (-1 + sqrt(2) wa - wa^2) / D,

   run once forward and once backward over the data (phaseless, four poles). ``wa`` is the bilinear
   transform's prewarped analogue frequency, so one pass is the digital Butterworth whose -3 dB point is
   exactly fd = 2.0775 CFC; the two passes square its gain, which puts the -3 dB point of the phaseless
   filter at fd (sqrt(2) - 1)^(1/4) = 1.665 CFC (the corridor's F_N = 1.65 CFC ... 5/3 CFC) and leaves
   -0.45 dB at F_H = CFC. **End padding:** before filtering, each end is extended by
   ``max(100 samples, 10 ms)`` (at most n - 1 samples) of its point reflection 2 x[0] - x[k] (the ISO 6487
   Annex A extension: it continues the value and the slope, so a constant or a straight line passes
   unchanged), and each pass starts at rest at its first padded value; the padding is cut off afterwards.
4. **Integration.** v(t) = v0 + integral of a (trapezoidal rule) from the start of the pre-impact offset
   window, where the vehicle still moves at v0 (the phaseless filter spreads a little of the pulse to just
   before T0; starting there keeps it), or from T0 when there are no pre-impact samples. The dynamic
   crush is C(t) = integral of v from T0 (C(T0) = 0). A velocity channel is filtered and used as v (a by
   central differences); a displacement channel is filtered, zeroed at T0 and used as C.

v0 is taken from the argument, else from the file's metadata, else (velocity channels) from v(T0).

**Already filtered channels.** A channel that carries a CFC class already (ISO-MME filter class A, B, C,
D = CFC 1000, 600, 180, 60, or a stated channel frequency class) is never filtered again: by default its
own class is used as it is, and asking for another class (or for unfiltered data) is an error. For data
as measured (filter class 0 or P, CSV and X-Y files) the default class is :data:`DEFAULT_CFC`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .readers import Pulse

CFC_CLASSES = (60, 180, 600, 1000)
"""The SAE J211-1 / ISO 6487 channel frequency classes."""
DEFAULT_CFC = 180
"""The class applied to data as measured when none is asked for (SAE J211 for vehicle structure
accelerations that are integrated)."""
AUTO = "auto"
"""``cfc=AUTO``: :data:`DEFAULT_CFC` for data as measured, a filtered channel's own class otherwise."""

J211_DESIGN_FACTOR = 2.0775
"""fd / CFC: the single-pass -3 dB (design) frequency of SAE J211-1 Appendix C (ISO 6487 uses 1.25 * 5/3)."""

OFFSET_WINDOW_S = 0.010
"""Default pre-impact window for the zero offset, s."""

OFFSET_BLOCK_S = 0.001
"""Block length of the offset-window check, s (at least 2 samples)."""
OFFSET_MIN_BLOCKS = 3
"""The offset-window check needs at least this many blocks (a shorter window is not checked)."""
OFFSET_DRIFT_MAX = 0.2
"""An offset window whose block means differ by more than this fraction of the pulse's CFC 60 peak ..."""
OFFSET_DRIFT_NOISE = 10.0
"""... and by more than this many standard errors of a block mean holds part of the impact."""

_PAD_MIN_SAMPLES = 100
_PAD_MIN_S = 0.010


def j211_coefficients(cfc: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The J211-1 Appendix C two-pole coefficients as ``(b, a)`` for ``scipy.signal.lfilter``.

    ``b = [a0, a1, a2]`` and ``a = [1, -b1, -b2]`` (J211 writes the feedback terms with a plus sign).
    Raises InputError when the design frequency 2.0775 CFC is not below the Nyquist frequency.
    """
    cfc = float(cfc)
    dt = float(dt)
    if not (math.isfinite(cfc) and cfc > 0):
        raise InputError("cfc", f"must be > 0, got {cfc:g}")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError("sampling interval", f"must be > 0, got {dt:g}")
    wd = 2.0 * math.pi * cfc * J211_DESIGN_FACTOR
    if wd * dt / 2.0 >= math.pi / 2.0:
        raise InputError("cfc", f"CFC {cfc:g} needs a sample rate above {2 * J211_DESIGN_FACTOR * cfc:g} Hz "
                         f"(the record has {1 / dt:g} Hz)")
    wa = math.sin(wd * dt / 2.0) / math.cos(wd * dt / 2.0)
    d = 1.0 + math.sqrt(2.0) * wa + wa * wa
    a0 = wa * wa / d
    a1 = 2.0 * a0
    a2 = a0
    b1 = -2.0 * (wa * wa - 1.0) / d
    b2 = (-1.0 + math.sqrt(2.0) * wa - wa * wa) / d
    return np.array([a0, a1, a2]), np.array([1.0, -b1, -b2])


def pad_length(n: int, dt: float) -> int:
    """Samples of point-reflection padding added at each end before filtering."""
    return int(min(max(_PAD_MIN_SAMPLES, math.ceil(_PAD_MIN_S / dt - 1e-9)), n - 1))


def cfc_filter(x: np.ndarray, dt: float, cfc: float) -> np.ndarray:
    """SAE J211-1 CFC filter of uniformly sampled data ``x`` (sample period ``dt`` in s), phaseless.

    The J211 two-pole recursion runs forward then backward over ``x`` extended at both ends by its
    point reflection (see the module docstring); each pass starts at rest at its first value.
    """
    from scipy.signal import lfilter, lfilter_zi

    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 3:
        raise InputError("data", f"the CFC filter needs at least 3 samples, got {x.size}")
    b, a = j211_coefficients(cfc, dt)
    npad = pad_length(x.size, dt)
    head = 2.0 * x[0] - x[npad:0:-1]
    tail = 2.0 * x[-1] - x[-2:-npad - 2:-1]
    ext = np.concatenate([head, x, tail])
    zi = lfilter_zi(b, a)
    y, _ = lfilter(b, a, ext, zi=zi * ext[0])
    y = y[::-1]
    y, _ = lfilter(b, a, y, zi=zi * y[0])
    y = y[::-1]
    return y[npad:npad + x.size]


def cumulative_trapezoid(y: np.ndarray, dt: float) -> np.ndarray:
    """Running integral of uniformly sampled ``y`` (trapezoidal rule), starting at 0."""
    out = np.zeros_like(y, dtype=float)
    if y.size > 1:
        out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1])) * dt
    return out


@dataclass(frozen=True)
class ProcessedPulse:
    """A pulse after the rules of this module: SI arrays on a uniform grid, t = 0 at first contact.

    Arrays start at the beginning of the integration window (``t[0] <= 0``); ``i0`` indexes T0.
    """

    t: np.ndarray
    """Time since first contact, s."""
    a: np.ndarray
    """Vehicle longitudinal acceleration (forward positive: a frontal impact makes it negative), m/s^2."""
    v: np.ndarray
    """Vehicle velocity towards the barrier, m/s."""
    crush: np.ndarray
    """Dynamic crush C(t) = displacement since first contact, m (0 before contact)."""
    raw: np.ndarray
    """The channel after time zero and offset removal, before filtering, in SI (same quantity as read)."""
    quantity: str
    """What the channel measured: ``acceleration``, ``velocity`` or ``displacement``."""
    i0: int
    """Index of first contact (t = 0)."""
    dt: float
    """Sample period, s."""
    v0: float
    """Impact speed, m/s."""
    v0_source: str
    """Where v0 came from: ``argument``, ``file`` or ``channel``."""
    cfc: int | None
    """CFC class of the data used, or None for unfiltered data."""
    t0_file: float
    """File time taken as first contact, s."""
    offset: float
    """Zero offset subtracted (SI units of the channel)."""
    offset_samples: int
    """Number of pre-impact samples the offset was averaged over."""
    mass: float | None
    """Vehicle mass from the file's metadata, kg, when it gave one."""
    source: str
    """Where the data came from (file path, channel) for reports."""
    cfc_applied: bool = False
    """Whether the CFC filter was applied here (False: unfiltered, or the channel came filtered)."""
    filter_class: str | None = None
    """The channel's ISO-MME filter class, when the file gives one."""
    warnings: tuple[str, ...] = ()
    """What the rules had to assume (one sentence each), e.g. a record that starts after the file's t = 0."""

    def after_contact(self) -> slice:
        """The slice of the arrays from first contact on."""
        return slice(self.i0, None)


def _finite_positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise InputError(name, f"must be a finite number > 0, got {value:g}")
    return value


def offset_window_drift(window: np.ndarray, after: np.ndarray, dt: float) -> tuple[float, float, float] | None:
    """(drift D, pulse scale S, block noise N) of a zero-offset window, or None when it is too short to tell.

    ``window`` holds the raw samples of the offset window, ``after`` the offset-removed channel from T0 on.
    D = largest minus smallest mean over consecutive blocks of :data:`OFFSET_BLOCK_S` (at least 2 samples)
    ending at the window's end; S = largest magnitude of the CFC 60 low-pass of ``after`` (``after`` itself
    when the sample rate is too low for CFC 60); N = median of the blocks' sample standard deviations over
    the square root of their length (the standard error of a block mean for white noise).
    """
    nb = max(2, round(OFFSET_BLOCK_S / dt))
    k = window.size // nb
    if k < OFFSET_MIN_BLOCKS or after.size < 3:
        return None
    blocks = np.asarray(window[window.size - k * nb:], dtype=float).reshape(k, nb)
    means = blocks.mean(axis=1)
    drift = float(means.max() - means.min())
    low = after if 1.0 / dt <= 2 * J211_DESIGN_FACTOR * 60 else cfc_filter(after, dt, 60)
    scale = float(np.max(np.abs(low)))
    noise = float(np.median(blocks.std(axis=1, ddof=1)) / math.sqrt(nb))
    return drift, scale, noise


def _check_offset_window(window: np.ndarray, after: np.ndarray, dt: float, *, t0_given: bool, t0: float,
                         from_file: bool, pulse: Pulse) -> None:
    """InputError when the zero-offset window evidently holds part of the impact (see the module docstring)."""
    found = offset_window_drift(window, after, dt)
    if found is None:
        return
    drift, scale, noise = found
    if not (drift > OFFSET_DRIFT_MAX * scale and drift > OFFSET_DRIFT_NOISE * noise):
        return
    block = 1e3 * max(2, round(OFFSET_BLOCK_S / dt)) * dt
    what = (f"its {block:g} ms block means differ by {drift:.3g} m/s^2, {100 * drift / scale:.0f} % of the pulse's "
            f"CFC 60 peak {scale:.3g} m/s^2 and {drift / noise if noise > 0 else math.inf:.0f} standard errors "
            f"(a sensor's offset is flat: at most {100 * OFFSET_DRIFT_MAX:g} % or {OFFSET_DRIFT_NOISE:g} are "
            "taken for one)")
    if t0_given:
        raise InputError("t0", f"the zero-offset window before first contact at `t0` = {t0:g} s holds part of the "
                         f"impact: {what}; give the file time of first contact (default: the file's t = 0)")
    if from_file:
        raise InputError("offset interval", f"the channel's Start/End offset interval holds part of the impact: "
                         f"{what}", pulse.describe())
    field = pulse.time_field or "time"
    raise InputError(field, f"the file's t = 0 is not first contact: the 10 ms zero-offset window before it holds "
                     f"part of the impact: {what}; give the file time of first contact as `t0`",
                     pulse.describe())


def resolve_cfc(pulse: Pulse, cfc: int | str | None) -> tuple[int | None, bool]:
    """(class of the data used, whether to filter here) for a requested ``cfc`` (a class, None for
    unfiltered, or :data:`AUTO`); InputError when a filtered channel is asked for anything else."""
    if isinstance(cfc, str) and cfc == AUTO:
        if pulse.filtered_cfc is not None:
            return int(pulse.filtered_cfc), False
        cfc = DEFAULT_CFC
    if cfc is not None and (isinstance(cfc, bool) or not isinstance(cfc, (int, np.integer))
                            or int(cfc) not in CFC_CLASSES):
        raise InputError("cfc", f"must be one of {', '.join(map(str, CFC_CLASSES))} (or none), got {cfc}")
    if pulse.filtered_cfc is not None:
        have = int(pulse.filtered_cfc)
        if cfc is None or int(cfc) != have:
            cls = f" (filter class {pulse.filter_class})" if pulse.filter_class else ""
            asked = "unfiltered data" if cfc is None else f"CFC {int(cfc)}"
            raise InputError("cfc", f"{pulse.describe()} is already filtered at CFC {have}{cls} and is never "
                             f"filtered again: {asked} cannot be had from it; use `cfc` {have} or leave `cfc` out")
        return have, False
    return (None, False) if cfc is None else (int(cfc), True)


def process(pulse: Pulse, *, cfc: int | str | None = AUTO, v0: float | None = None,
            t0: float | None = None) -> ProcessedPulse:
    """Apply the module's rules to a read pulse; ``cfc=None`` leaves the data unfiltered, ``AUTO`` (the
    default) takes :data:`DEFAULT_CFC` or a filtered channel's own class.

    Parameters
    ----------
    pulse
        A read pulse (:func:`~fraccrash.pulse.read_pulse`).
    cfc
        The CFC class, ``AUTO`` or None (unfiltered).
    v0
        Impact speed (m/s), when the file gives none or to override it.
    t0
        Time of first contact (s, in the file's time), instead of the detected one.

    Returns
    -------
    ProcessedPulse
        The pulse from first contact, filtered, with velocity and crush, and the rules applied.
    """
    cfc, apply = resolve_cfc(pulse, cfc)
    t = np.asarray(pulse.t, dtype=float)
    x = np.asarray(pulse.values, dtype=float)
    dt = pulse.dt
    n = t.size
    if n < 3:
        raise InputError("data", f"a pulse needs at least 3 samples, got {n}")

    # 1. time zero
    t0_given = t0 is not None
    if t0 is not None:
        t0 = float(t0)
        if not math.isfinite(t0) or t0 < t[0] - 0.5 * dt or t0 > t[-1]:
            raise InputError("t0", f"must lie within the record [{t[0]:g}, {t[-1]:g}] s, got {t0:g}")
    elif t[0] <= 0.5 * dt and t[-1] > 0:
        t0 = 0.0
    else:
        t0 = float(t[0])
    notes = []
    if not t0_given and t[0] > 0.5 * dt:
        notes.append(f"the record starts {1e3 * t[0]:.4g} ms after the file's time zero (first contact): its first "
                     "sample is taken as first contact, so the start of the impact may be missing and there is no "
                     "pre-impact window for the zero offset")
    i0 = int(np.clip(np.rint((t0 - t[0]) / dt), 0, n - 1))
    if i0 >= n - 2:
        raise InputError("data", "fewer than 3 samples after first contact")
    tt = (np.arange(n) - i0) * dt

    # 2. zero offset over the pre-impact window
    idx = np.arange(n)
    if pulse.offset_window is not None:
        # the file's interval in file time, to the nearest samples, and before contact
        lo = int(np.ceil((pulse.offset_window[0] - t[0]) / dt - 1e-6))
        hi = int(np.floor((pulse.offset_window[1] - t[0]) / dt + 1e-6))
        pre = (idx >= lo) & (idx <= hi) & (idx < i0)
    else:
        m = max(1, round(OFFSET_WINDOW_S / dt))
        pre = (idx >= i0 - m) & (idx < i0)
    if not pre.any() and i0 > 0:
        pre = idx < i0
    offset = 0.0
    if pulse.quantity == "acceleration" and pre.any():
        offset = float(np.mean(x[pre]))
        _check_offset_window(x[pre], x[i0:] - offset, dt, t0_given=t0_given, t0=t0,
                             from_file=pulse.offset_window is not None, pulse=pulse)
    raw = x - offset
    if pulse.quantity == "displacement":
        raw = x - x[i0]

    # 3. CFC filter over the whole record
    y = cfc_filter(raw, dt, int(cfc)) if apply else raw

    # 4. integration, from the start of the pre-impact window (or T0)
    istart = int(np.argmax(pre)) if pre.any() else i0
    sl = slice(istart, None)
    j0 = i0 - istart
    tt = tt[sl]
    y = y[sl]
    raw = raw[sl]

    v0_source = "argument"
    if v0 is None and pulse.v0 is not None:
        v0, v0_source = pulse.v0, "file"
    if pulse.quantity == "acceleration":
        if v0 is None:
            raise InputError("v0", "the impact speed is unknown: the file gives none, pass `v0` (m/s)")
        v0 = _finite_positive("v0", v0)
        a = y
        v = v0 + cumulative_trapezoid(a, dt)
        if t0_given and v[-1] > v0 * (1.0 + 1e-6):  # the offset window before a late T0 holds the impact
            raise InputError("t0", f"first contact at `t0` = {t0:g} s makes the velocity rise to {v[-1]:.3g} m/s, "
                             f"above v0 = {v0:.3g} m/s: the zero-offset window before it holds part of the impact; "
                             "give the file time of first contact (default: the file's t = 0)")
        crush = cumulative_trapezoid(v, dt)
        crush = crush - crush[j0]
    elif pulse.quantity == "velocity":
        if v0 is None:
            v0, v0_source = float(y[j0]), "channel"
        v0 = _finite_positive("v0", v0)
        v = y
        a = np.gradient(v, dt)
        crush = cumulative_trapezoid(v, dt)
        crush = crush - crush[j0]
    elif pulse.quantity == "displacement":
        crush = y - y[j0]
        v = np.gradient(crush, dt)
        if v0 is None:
            v0, v0_source = float(v[j0]), "channel"
        v0 = _finite_positive("v0", v0)
        a = np.gradient(v, dt)
    else:  # pragma: no cover - readers only produce the three quantities
        raise InputError("quantity", f"unknown quantity {pulse.quantity!r}")
    # a barrier impact cannot give back more speed than it took: a rebound faster than v0 (restitution > 1)
    # would create energy, so the channel's unit or scale is wrong (m/s^2 read as g, say)
    v_min = float(np.min(v[j0:]))
    if not math.isfinite(v_min) or v_min < -v0 * (1.0 + 1e-6):
        raise InputError("unit", f"the {pulse.quantity} integrates to a rebound of {-v_min:.4g} m/s, faster than the "
                         f"impact speed v0 = {v0:.4g} m/s (restitution > 1 creates energy): check the channel's unit "
                         f"and scale", pulse.describe())
    crush = np.where(tt < 0, 0.0, crush)
    frozen = []
    for arr in (tt, a, v, crush, raw):
        arr = np.ascontiguousarray(arr, dtype=float)
        arr.setflags(write=False)
        frozen.append(arr)
    return ProcessedPulse(t=frozen[0], a=frozen[1], v=frozen[2], crush=frozen[3], raw=frozen[4],
                          quantity=pulse.quantity, i0=j0, dt=dt, v0=float(v0), v0_source=v0_source,
                          cfc=None if cfc is None else int(cfc), t0_file=float(t0),
                          offset=offset, offset_samples=int(pre.sum()) if pulse.quantity == "acceleration" else 0,
                          mass=pulse.mass, source=pulse.describe(), cfc_applied=apply,
                          filter_class=getattr(pulse, "filter_class", None), warnings=tuple(notes))
