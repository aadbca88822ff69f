"""The library's vocabulary the help texts quote, copied so that ``--help`` imports nothing heavy.

tests/cli/test_startup.py checks each copy against the library's own constant.
"""

CFC_CLASSES = (60, 180, 600, 1000)
"""``fraccrash.pulse.processing.CFC_CLASSES``."""
AUTO = "auto"
"""``fraccrash.pulse.processing.AUTO``."""
DEFAULT_CFC = 180
"""``fraccrash.pulse.processing.DEFAULT_CFC``."""
UNIT_NAMES = ("g", "m/s^2", "m/s", "km/h", "m", "mm")
"""``fraccrash.pulse.readers.UNIT_NAMES``."""
QUANTITIES = ("displacement", "velocity", "acceleration")
"""``fraccrash.data.QUANTITIES``."""
MAX_AXES = 3
"""``fraccrash.atlas.MAX_AXES``."""
