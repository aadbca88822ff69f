"""The scheme interface: what a time-stepping method must provide.

Contract for anyone adding a scheme (the model is the problem, the scheme the method, the
:class:`~fraccrash.result.SimulationResult` the answer; ``simulate`` joins them):

1. Subclass :class:`Scheme` and set the class attributes ``name`` (the registry key, used in model files
   and on the command line), ``order`` (the convergence order in dt of x(t) over a whole impact,
   events included, that its convergence test asserts) and ``description`` (one line).
2. Implement :meth:`Scheme.integrate` taking a validated dimensionless :class:`~fraccrash.model.Model`,
   a step ``dt`` and a final time ``t_end``. It returns a :class:`RawTrajectory` on the grid it used,
   starting at t = 0 with x = 0, v = 1 (eq. 9), and ending at ``t_end`` or at the end of the impact,
   whichever comes first.
3. Rod forces are >= 0 (unilateral contact); each rod's deformation history starts at its own first
   contact and is carried through separation and re-contact (schemes reproducing a published algorithm
   that does otherwise say so in their docstring).
4. Every event (contact, approach end, separation, recontact, capture, impact end) is returned as an
   :class:`~fraccrash.events.Event` with its time and rod; the scheme states whether times are located
   inside the step or taken at grid points.
5. The scheme prints nothing and keeps no state between calls: calling ``integrate`` twice with the same
   arguments gives the same arrays.
6. Set ``energy_tolerance``: the largest energy created (minus the energy residual, relative to the
   initial kinetic energy) that the scheme's own error can produce on an admissible run; a larger one is
   reported as an invariant violation (:class:`~fraccrash.result.Invariants`). ``friction[n]`` is the
   friction acting on [t_n, t_{n+1}]; a step in which the Coulomb force changes direction (the block
   reverses inside it) is listed in ``friction_switch``, its ``friction[n]`` being the step's mean friction
   (the check that friction never acts along the motion then only asks ``abs(friction[n]) <= mu`` there); a
   scheme whose forces jump at nodes returns their left limits in ``forces_left``.
7. Register the class with :func:`register_scheme`; it becomes selectable by name everywhere. Options
   are constructor arguments; a configured instance (or the class) is accepted wherever a name is
   (``simulate(model, scheme=PT2Scheme(memory="direct"))``).
8. Set ``supports_slider = True`` only if the scheme integrates rods with a plastic slider
   (``Rod.yield_force``) and returns their plastic sets in ``RawTrajectory.plastic`` with
   the ``yield`` / ``yield-end`` events; :func:`~fraccrash.simulate.simulate` refuses such a model for
   any other scheme before the run starts.
9. Set ``supports_tolerance = True`` only if ``integrate`` also takes ``rtol`` and ``atol`` (keywords; both
   0: fixed steps, the results unchanged) and then chooses its steps by an error estimate, with ``dt`` the
   first and the largest step, returning ``RawTrajectory.rejected`` and ``error_estimate``;
   :func:`~fraccrash.simulate.simulate` refuses a tolerance for any other scheme before the run starts.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..events import Event
from ..model import Model
from ..result import Status


@dataclass(frozen=True)
class RawTrajectory:
    """What a scheme returns: arrays on its grid and the events, all dimensionless."""

    t: np.ndarray
    """Grid times, shape (n,)."""
    x: np.ndarray
    """Displacement of the block (crush), shape (n,)."""
    v: np.ndarray
    """Velocity, shape (n,)."""
    a: np.ndarray
    """Acceleration -(sum f + q), shape (n,)."""
    forces: np.ndarray
    """Rod forces, shape (rods, n)."""
    friction: np.ndarray
    """Friction force q (positive opposes forward motion), shape (n,): q[n] acts on [t_n, t_{n+1}]
    (Coulomb friction is constant while the block slides; while it sticks x does not move)."""
    phase: np.ndarray
    """Phase code per step, index into :data:`fraccrash.events.PHASES`."""
    events: tuple[Event, ...]
    """Events in time order."""
    status: Status
    """Why the integration stopped."""
    forces_left: np.ndarray | None = None
    """Left limits of the rod forces at the nodes, shape (rods, n), where a force jumps at a node (a
    Kelvin-Voigt rod's contact); None: the forces are continuous at every node."""
    plastic: np.ndarray | None = None
    """Plastic set p of each rod's slider, shape (rods, n); None: the model has no slider."""
    rejected: int = 0
    """Steps rejected by the error control (0 with fixed steps)."""
    error_estimate: float = float("nan")
    """Error-controlled runs: the sum of the accepted steps' local error estimates in x; NaN otherwise."""
    friction_switch: tuple[int, ...] = ()
    """Steps n in which the Coulomb force changed direction (a reversal inside the step, ``gl``): friction[n] is
    then the step's mean friction, +mu s until v = 0 and -mu s after, not a force acting on the whole step.
    Empty where friction is constant on every step (``pt2`` puts every reversal on a node)."""


class Scheme(ABC):
    """A time-stepping method for :class:`~fraccrash.model.Model` (see the module docstring)."""

    name: str = ""
    order: float = 0.0
    description: str = ""
    energy_tolerance: float = 1e-9
    supports_slider: bool = False
    supports_tolerance: bool = False

    @abstractmethod
    def integrate(self, model: Model, dt: float, t_end: float) -> RawTrajectory:
        """Integrate ``model`` from t = 0 with step ``dt`` until ``t_end`` or the end of the impact."""


SCHEMES: dict[str, type[Scheme]] = {}
DEFAULT_SCHEME = "pt2"


def register_scheme(cls: type[Scheme]) -> type[Scheme]:
    """Class decorator: make a scheme selectable by its ``name``.

    Parameters
    ----------
    cls
        A :class:`Scheme` subclass with a ``name``.

    Returns
    -------
    type
        ``cls`` itself (so that it can be used as a decorator).
    """
    if not cls.name:
        raise TypeError(f"{cls.__name__} has no name")
    SCHEMES[cls.name] = cls
    return cls


def get_scheme(scheme: str | Scheme | type[Scheme] | None) -> Scheme:
    """The scheme to run: a registered name (the default when None), a configured :class:`Scheme`
    instance (returned as it is, e.g. ``PT2Scheme(memory="direct")``) or a :class:`Scheme` subclass
    (instantiated with its defaults), as :func:`scipy.integrate.solve_ivp` takes a method name or class.

    Parameters
    ----------
    scheme
        Name, instance, class or None.

    Returns
    -------
    Scheme
        An instance ready to :meth:`~Scheme.integrate`.
    """
    if isinstance(scheme, Scheme):
        return scheme
    if isinstance(scheme, type) and issubclass(scheme, Scheme):
        return scheme()
    key = DEFAULT_SCHEME if scheme is None else scheme
    if not isinstance(key, str):
        raise InputError("scheme", f"must be a scheme name or a fraccrash.schemes.Scheme, got {type(key).__name__}")
    if key not in SCHEMES:
        raise InputError("scheme", f"unknown scheme {key!r} (one of {', '.join(sorted(SCHEMES))})")
    return SCHEMES[key]()


def check_slider_support(scheme: Scheme, yielding: Sequence[str]) -> None:
    """Refuse a scheme without plastic sliders (contract item 8) for a model whose rods ``yielding``
    (names) have one, before any run starts.

    Parameters
    ----------
    scheme
        The scheme that would run.
    yielding
        Names of the rods with a slider (empty: nothing to check).

    Returns
    -------
    None
        Raises :class:`~fraccrash.errors.InputError` naming the first rod's ``yield_force`` instead.
    """
    if yielding and not scheme.supports_slider:
        raise InputError(f"{yielding[0]}.yield_force", f"scheme {scheme.name!r} has no plastic slider; use scheme "
                         "'pt2' (the default) or 'gl' for rods that yield, or remove yield_force")


def check_tolerance_support(scheme: Scheme, field: str | None) -> None:
    """Refuse error-controlled stepping (contract item 9) for a scheme with fixed steps only, before any run.

    Parameters
    ----------
    scheme
        The scheme that would run.
    field
        Where the tolerance was given (``rtol`` for an argument, ``simulation.rtol`` for a model's
        setting), or None when no tolerance was given (nothing to check).

    Returns
    -------
    None
        Raises :class:`~fraccrash.errors.InputError` naming ``field`` instead.
    """
    if field is not None and not scheme.supports_tolerance:
        raise InputError(field, f"scheme {scheme.name!r} has fixed steps only; use scheme 'pt2' (the default) for "
                         "error-controlled stepping, or give no rtol/atol")
