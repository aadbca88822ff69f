"""Importing fraccrash, every module of it, and drawing figures leaves matplotlib's global state alone:
no backend is selected, pyplot is never imported, no rcParam changes (a notebook keeps its inline plots)."""

import subprocess
import sys

CODE = r"""
import importlib, pkgutil, sys
import matplotlib
raw = lambda: {k: dict.__getitem__(matplotlib.rcParams, k) for k in list(dict.keys(matplotlib.rcParams))}
before = raw()  # read without resolving the backend (reading rcParams["backend"] would import pyplot)
backend = matplotlib.rcParams._get_backend_or_none()
import fraccrash
for info in pkgutil.walk_packages(fraccrash.__path__, "fraccrash."):
    if info.name != "fraccrash.__main__":
        importlib.import_module(info.name)
import fraccrash as fc
from fraccrash.plotting.simulation import trajectory_figure
fig = trajectory_figure(fc.simulate(fc.load_model("examples/paper-one-rod.toml")))
assert fig.axes, "no axes drawn"
assert "matplotlib.pyplot" not in sys.modules, "pyplot imported"
assert matplotlib.rcParams._get_backend_or_none() == backend, "backend switched"
changed = sorted(k for k, v in raw().items() if str(before.get(k)) != str(v))
assert not changed, changed
print("OK")
"""


def test_importing_and_plotting_change_no_matplotlib_state():
    proc = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().endswith("OK")
