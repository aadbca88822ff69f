"""The top-level names: imported on first use, each the object of its home module."""

import subprocess
import sys

CODE = r"""
import sys
import fraccrash
heavy = sorted({m.split('.')[0] for m in sys.modules} & {"numpy", "scipy", "matplotlib", "numba"})
assert not heavy, heavy
from fraccrash import Dataset, fit, process, read_pulse, run_atlas, simulate
import fraccrash.atlas, fraccrash.data, fraccrash.fit.search, fraccrash.pulse, fraccrash.simulate
assert fit is fraccrash.fit is sys.modules["fraccrash.fit.search"].fit
assert simulate is fraccrash.simulate is sys.modules["fraccrash.simulate"].simulate
assert Dataset is fraccrash.data.Dataset and run_atlas is fraccrash.atlas.run_atlas
assert read_pulse is fraccrash.pulse.read_pulse and process is fraccrash.pulse.process
assert set(fraccrash.__all__) <= set(dir(fraccrash))
for name in fraccrash.__all__:
    getattr(fraccrash, name)
print("OK")
"""


def test_top_level_names_are_lazy_and_the_home_modules_objects():
    proc = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "OK"
