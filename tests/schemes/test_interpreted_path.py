"""The kernels run without the compiler (NUMBA_DISABLE_JIT=1) and give the same numbers (paper, gl, pt2)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import fraccrash as fc

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

SCRIPT = """
import json, fraccrash as fc
m = fc.load_model({path!r}).with_values({{"friction.mu": 3.3}})
out = {{}}
for s in ("paper", "gl", "pt2"):
    r = fc.simulate(m, scheme=s, dt=2e-3, t_end=0.3)
    out[s] = {{"x": r.x.tolist(), "events": [[e.t, e.kind.value, e.rod] for e in r.events]}}
r = fc.simulate(m, dt=2e-3, t_end=0.3, rtol=1e-6)
out["pt2-rtol"] = {{"x": r.x.tolist(), "events": [[e.t, e.kind.value, e.rod] for e in r.events]}}
print(json.dumps(out))
"""


def test_interpreted_equals_compiled():
    path = str(EXAMPLES / "paper-two-rod-fractional.toml")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-c", SCRIPT.format(path=path)], capture_output=True, text=True,
                          env=env, timeout=300, check=True)
    interpreted = json.loads(proc.stdout)
    model = fc.load_model(path).with_values({"friction.mu": 3.3})
    for scheme in ("paper", "gl", "pt2", "pt2-rtol"):
        if scheme == "pt2-rtol":   # error-controlled steps
            r = fc.simulate(model, dt=2e-3, t_end=0.3, rtol=1e-6)
        else:
            r = fc.simulate(model, scheme=scheme, dt=2e-3, t_end=0.3)
        # fastmath reassociates the history sums in the compiled path: last-bit differences only
        np.testing.assert_allclose(interpreted[scheme]["x"], r.x, rtol=1e-12, atol=1e-14)
        assert [ev[1:] for ev in interpreted[scheme]["events"]] == [[e.kind.value, e.rod] for e in r.events]
