"""Optional compilation: numba's ``njit`` when importable, else the identity.

``NUMBA_DISABLE_JIT=1`` (numba's own switch) runs every kernel as plain Python; the test suite uses it to
check that the interpreted path gives the same numbers as the compiled one.

Two compile options keep the first run short (issue 12: the first ``simulate`` after installing compiled
for 16 s):

* ``cache=True``: compiled kernels are stored beside their module (``__pycache__``, writable in a venv's
  site-packages) or, where that is read-only, in numba's per-user cache, so only the first run compiles;
* one compilation per argument *type*: numba compiles a kernel called from another kernel once more for
  every distinct constant it is called with (``Literal[int](0)``, ``Literal[bool](False)``), which
  doubled the cost of the pt2 step functions and made six copies of the event recorder. The dispatchers
  made here type their arguments without the literal values, so each kernel compiles once per type
  signature; no kernel here needs a constant's value at compile time.
"""

from __future__ import annotations

try:  # pragma: no cover - exercised by the environment, not by branches
    from numba import njit as _numba_njit
    from numba.core import types as _types
    from numba.core.dispatcher import Dispatcher as _Dispatcher

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False


def _one_compilation_per_type(dispatcher):
    """Make ``dispatcher`` drop literal values from the argument types it is typed (and compiled) with."""
    if not isinstance(dispatcher, _Dispatcher):  # NUMBA_DISABLE_JIT: the plain function
        return dispatcher
    typed = dispatcher.get_call_template

    def get_call_template(args, kws):
        return typed(tuple(_types.unliteral(a) for a in args), {k: _types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    return dispatcher


def njit(*args, **kwargs):
    """``numba.njit`` with caching on and one compilation per argument type, or a no-op without numba."""
    if HAVE_NUMBA:
        kwargs.setdefault("cache", True)
        made = _numba_njit(*args, **kwargs)
        if args and callable(args[0]):
            return _one_compilation_per_type(made)
        return lambda f: _one_compilation_per_type(made(f))
    if args and callable(args[0]):
        return args[0]
    return lambda f: f
