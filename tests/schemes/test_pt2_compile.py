"""How the pt2 kernels compile: once per type, ahead on two cores when the cache is empty, same numbers.

* every compiled function of the kernel has exactly one signature after runs of varied models (a second
  one would be a second compilation on the first run);
* the helper signatures compiled ahead of ``run_pt2`` (``_pt2_kernel.SIGNATURES``) are the ones numba
  infers inside it: compiling them adds no second entry to any helper's cache;
* a first run with an empty cache (a fresh ``NUMBA_CACHE_DIR``) compiles the child's helpers in the child
  only, and gives the same trajectory, bit for bit, as this process (the interpreted kernel is checked
  in test_interpreted_path.py).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fraccrash as fc
from fraccrash._jit import HAVE_NO_REFCOUNT, HAVE_NUMBA, compile_helpers, signature
from fraccrash.model import Friction, Model, Rod, Simulation
from fraccrash.schemes import _pt2_kernel as K

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
pytestmark = pytest.mark.skipif(not HAVE_NUMBA or os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"),
                                reason="needs the compiler")

MODELS = [
    fc.load_model(EXAMPLES / "paper-two-rod-fractional.toml"),
    Model(rods=(Rod("a", 1.0, 0.5, 0.05, 10.0, gap=0.0, yield_force=1.5, hardening=2.0),
                Rod("b", 0.6, 0.8, 0.0, 20.0, gap=0.05)), friction=Friction(0.3, "after-approach"),
          simulation=Simulation(2.0, 2e-3)),
    Model(rods=(Rod("a", 1.0, 1.0, 0.0, 5.0, gap=0.0, yield_force=0.8), Rod("b", 0.5, 2.0, 1e-4, 8.0,
                                                                             engage_time=0.02)),
          friction=Friction(0.5, "always"), simulation=Simulation(1.5, 2e-3)),
]


def _dispatchers():
    from numba.core.dispatcher import Dispatcher

    return {name: d for name, d in vars(K).items() if isinstance(d, Dispatcher)}


def test_one_signature_per_compiled_function():
    for m in MODELS:
        fc.simulate(m)
    for name, d in _dispatchers().items():
        assert len(d.signatures) <= 1, (name, d.signatures)


def test_signatures_compiled_ahead_are_the_ones_run_pt2_uses():
    fc.simulate(MODELS[0])  # run_pt2 compiled here or earlier: each helper cached with the types it is called with
    compile_helpers(K.__name__, K.SIGNATURES, list(K.SIGNATURES))
    for name, spec in K.SIGNATURES.items():
        d = getattr(K, name)
        cached = {key[0] for key in d._cache._cache_file._load_index()}
        assert cached == {signature(spec)}, (name, cached)


FIRST_RUN = """
import json, time
from numba.core import event
compiled = []
class L(event.Listener):
    def on_start(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__name__)
    def on_end(self, ev):
        pass
event.register("numba:compile", L())
import fraccrash as fc
r = fc.simulate(fc.load_model({path!r}), dt=1e-3)
print(json.dumps({{"compiled": compiled, "x": r.x.tolist(), "f": [list(v) for v in r.forces.values()]}}))
"""


def test_first_run_compiles_on_two_cores_with_the_same_numbers(tmp_path):
    path = str(EXAMPLES / "paper-two-rod-fractional.toml")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, "-c", FIRST_RUN.format(path=path)], capture_output=True, text=True,
                          env=env, timeout=600, check=True)
    first = json.loads(proc.stdout)
    assert "run_pt2" in first["compiled"]
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if cores >= 2:
        # compiled by the child (found in the cache by this process), not here
        assert "_illinois" not in first["compiled"] and "_trial" not in first["compiled"], first["compiled"]
        assert any(p.name.startswith("_pt2_kernel._illinois") for p in (tmp_path / "cache").rglob("*.nbi"))
    r = fc.simulate(fc.load_model(path), dt=1e-3)
    assert np.array_equal(first["x"], r.x) and np.array_equal(first["f"], [list(v) for v in r.forces.values()])



@pytest.mark.skipif(not HAVE_NO_REFCOUNT, reason="this numba has no _nrt option")
def test_pt2_kernels_compile_without_reference_counting():
    # every compiled function of the kernel (and the event recorder) only reads and writes arrays its caller
    # owns: numba's atomic reference counts were about a quarter of a run's time (perf, issue 14)
    from fraccrash.schemes._codes import record_event

    fc.simulate(MODELS[0])
    for name, d in list(_dispatchers().items()) + [("record_event", record_event)]:
        if d.py_func.__module__ == K.__name__ or name == "record_event":
            assert d.targetoptions.get("_nrt") is False, name
