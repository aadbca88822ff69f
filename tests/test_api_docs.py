"""The API reference (docs/api.md) documents each public function's parameters and return value."""

import importlib
import inspect
import re
from pathlib import Path

import pytest

API = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text()
FUNCTIONS = re.findall(r"\.\. autofunction:: ([\w.]+)", API)


def _resolve(dotted):
    module, _, name = dotted.rpartition(".")
    return getattr(importlib.import_module(module), name)


def test_the_reference_lists_the_top_level_functions():
    import fraccrash

    for name in ("simulate", "fit", "read_pulse", "process", "run_atlas", "load_model", "dump_model"):
        obj = getattr(fraccrash, name)
        assert any(_resolve(f) is obj for f in FUNCTIONS), name


def _documented(doc: str) -> set[str]:
    """The names the Parameters section describes (``a, b`` or ``a : type`` entries)."""
    section = doc.split("Parameters\n----------\n", 1)[1]
    section = re.split(r"\n\w[\w ]*\n-{3,}\n", section, maxsplit=1)[0]
    names: set[str] = set()
    for line in section.splitlines():
        if line and not line[0].isspace():
            names.update(n.strip() for n in line.split(":")[0].split(","))
    return names


@pytest.mark.parametrize("dotted", FUNCTIONS)
def test_each_function_has_parameters_and_returns_sections(dotted):
    obj = _resolve(dotted)
    doc = inspect.getdoc(obj) or ""
    params = set(inspect.signature(obj).parameters)
    if params:
        assert "Parameters\n----------" in doc, dotted
        assert _documented(doc) == params, dotted
    assert "Returns\n-------" in doc, dotted
