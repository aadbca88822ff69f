"""Optional compilation: numba's ``njit`` when importable, else the identity.

``NUMBA_DISABLE_JIT=1`` (numba's own switch) runs every kernel as plain Python; the test suite uses it to
check that the interpreted path gives the same numbers as the compiled one.

Two compile options keep the first run short (issue 12: the first ``simulate`` after installing compiled
for 16 s):

* ``cache=True``: compiled kernels are stored beside their module (``__pycache__``, writable in a venv's
  site-packages) or, where that is read-only, in numba's per-user cache, so only the first run compiles;
* ``helper=True`` for a kernel called only from other kernels: numba then builds neither its Python
  entry point nor its C one (``no_cpython_wrapper``, ``no_cfunc_wrapper``). Building those two wrappers
  took about a fifth of the first run's compilation (2.2 s of 10.7 s CPU for the pt2 kernels);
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

HAVE_NO_REFCOUNT = False
"""numba's CPU target takes ``_nrt=False`` (compile without its runtime: no reference counting). The pt2
kernels are built so: they only read and write arrays their caller owns, and the atomic reference counts
numba keeps for every array passed to a helper, and every view of one, were about a quarter of their time
(measured with perf on the paper's two-rod model: NRT_incref and NRT_decref were the two hottest
instructions). An underscore option of numba's, so it is only used where numba has it."""
if HAVE_NUMBA:  # pragma: no branch
    try:
        from numba.core.cpu import CPUTargetOptions as _CPUTargetOptions

        HAVE_NO_REFCOUNT = hasattr(_CPUTargetOptions, "_nrt")
    except ImportError:  # pragma: no cover - a numba without that module
        HAVE_NO_REFCOUNT = False


def _one_compilation_per_type(dispatcher):
    """Make ``dispatcher`` drop literal values from the argument types it is typed (and compiled) with."""
    if not isinstance(dispatcher, _Dispatcher):  # NUMBA_DISABLE_JIT: the plain function
        return dispatcher
    typed = dispatcher.get_call_template

    def get_call_template(args, kws):
        return typed(tuple(_types.unliteral(a) for a in args), {k: _types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    return dispatcher


def njit(*args, helper: bool = False, refcount: bool = True, **kwargs):
    """``numba.njit`` with caching on and one compilation per argument type, or a no-op without numba.

    ``helper=True``: the function is only called from compiled code (it cannot be called from Python).
    ``refcount=False``: the function allocates no array and returns none, so numba's runtime reference
    counting (an atomic increment and decrement for every array argument, view and slice) is left out;
    see HAVE_NO_REFCOUNT.
    """
    if HAVE_NUMBA:
        kwargs.setdefault("cache", True)
        if helper:
            kwargs.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)
        if not refcount and HAVE_NO_REFCOUNT:
            kwargs["_nrt"] = False
        made = _numba_njit(*args, **kwargs)
        if args and callable(args[0]):
            return _one_compilation_per_type(made)
        return lambda f: _one_compilation_per_type(made(f))
    if args and callable(args[0]):
        return args[0]
    return lambda f: f


# -- compiling a kernel's helpers on two cores, the first time only -------------------------------------------

_TYPE_CODES = {"f8": "float64", "i8": "int64", "b1": "boolean"}
_ARRAY_CODES = {"F": "float64", "I": "int64", "B": "int8"}


def signature(spec: str) -> tuple:
    """numba argument types from a compact spec: ``f8 i8 b1`` scalars, ``F2`` a C-contiguous 2-d float64
    array (``I`` int64, ``B`` int8)."""
    out = []
    for code in spec.split():
        if code in _TYPE_CODES:
            out.append(getattr(_types, _TYPE_CODES[code]))
        else:
            out.append(_types.Array(getattr(_types, _ARRAY_CODES[code[0]]), int(code[1:]), "C"))
    return tuple(out)


def is_cached(dispatcher) -> bool:
    """Whether numba's cache holds a valid compiled version of ``dispatcher`` (False when unsure)."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # pragma: no cover - a numba without this layout: assume nothing is cached
        return False


def compile_helpers(module: str, plan: dict[str, str], names) -> None:
    """Compile the helpers ``names`` of ``module`` for the signatures in ``plan`` (each is then cached)."""
    import importlib

    mod = importlib.import_module(module)
    for name in names:
        getattr(mod, name).compile(signature(plan[name]))


def compile_on_two_cores(driver, module: str, plan: dict[str, str], child: list[str], own: list[str],
                         timeout: float = 120.0) -> None:
    """Cut the first compilation of the kernel ``driver`` (the cache empty) by about the time of ``child``.

    numba compiles in the calling process on one core, and a kernel's helpers are independent of one
    another: a child process compiles the helpers ``child`` of ``module`` (they land in numba's cache)
    while this one compiles ``own``; the driver, compiled next, then loads the child's helpers from the
    cache instead of compiling them. Does nothing when numba is missing or disabled, on one core, or when
    the driver is compiled or cached already (the first check costs a few hundred nanoseconds). Nothing
    global changes: the child gets this process's environment, and if it fails this process simply
    compiles what is missing itself.
    """
    if not HAVE_NUMBA or not isinstance(driver, _Dispatcher) or driver.overloads:
        return
    import os
    import subprocess
    import sys

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if is_cached(driver) or cores < 2:
        return
    code = f"from fraccrash._jit import compile_helpers; compile_helpers({module!r}, {plan!r}, {child!r})"
    try:
        proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    except (OSError, ValueError):  # pragma: no cover - no process can be started: compile everything here
        return
    try:
        compile_helpers(module, plan, own)
    finally:
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:  # pragma: no cover
            proc.kill()
            proc.wait()
