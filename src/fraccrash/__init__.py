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
    "simulate": "simulate", "SIUnits": "units",
}

__all__ = ["FraccrashError", "InputError", "Event", "EventKind", "Script", "Friction", "Model", "Rod",
           "Simulation", "load_model", "dump_model", "model_from_dict", "SimulationResult", "ZenerLaw",
           "SCHEMES", "DEFAULT_SCHEME", "simulate", "SIUnits", "__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fraccrash' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """``fraccrash.simulate`` is the function, as with eager imports, even once the submodule of the same
    name is loaded (the import system then sets the package attribute to the submodule)."""

    def __setattr__(self, name: str, value) -> None:
        if name == "simulate" and isinstance(value, types.ModuleType) and hasattr(value, "simulate"):
            value = value.simulate
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
