"""fraccrash: fractional-order viscoelastic lumped models of vehicle crashes.

Model (section 2 of the paper), schemes (section 3), results with events, scripts and energy.

The public names are imported on first use (PEP 562), so that ``import fraccrash.cli`` (the command
line's ``--help`` and ``--version``) does not pay for numpy, scipy, matplotlib and numba.
"""

from __future__ import annotations

import importlib
import sys
import types

__version__ = "0.1.0"

_EXPORTS = {
    "FraccrashError": "errors", "InputError": "errors",
    "Event": "events", "EventKind": "events", "Script": "events",
    "Friction": "model", "Model": "model", "Rod": "model", "Simulation": "model",
    "dump_model": "modelfile", "load_model": "modelfile", "model_from_dict": "modelfile",
    "SimulationResult": "result", "ZenerLaw": "rheology",
    "SCHEMES": "schemes", "DEFAULT_SCHEME": "schemes",
    "simulate": "simulate", "SIUnits": "units", "Status": "result",
    "fit": "fit", "FitResult": "fit", "Dataset": "data", "read_pulse": "pulse", "process": "pulse",
    "run_atlas": "atlas", "make_spec": "atlas",
}

__all__ = ["FraccrashError", "InputError", "Event", "EventKind", "Script", "Friction", "Model", "Rod",
           "Simulation", "load_model", "dump_model", "model_from_dict", "SimulationResult", "ZenerLaw",
           "SCHEMES", "DEFAULT_SCHEME", "simulate", "SIUnits", "Status", "fit", "FitResult", "Dataset", "read_pulse",
           "process", "run_atlas", "make_spec", "__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fraccrash' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


_SHADOWED = ("simulate", "fit")
"""Functions named like the submodule that holds them."""


class _Package(types.ModuleType):
    """``fraccrash.simulate`` and ``fraccrash.fit`` are the functions, as with eager imports, even once the
    submodule of the same name is loaded (the import system then sets the package attribute to the
    submodule; ``from fraccrash.fit import FitResult`` reaches the submodule all the same)."""

    def __setattr__(self, name: str, value) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType) and hasattr(value, name):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
