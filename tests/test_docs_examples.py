"""Every ```python block of the README and of the documentation pages runs as written.

Each block runs in a fresh namespace from the repository root, so that the paths in the examples
(``examples/...``) are the ones a reader uses. A block that raises fails the test with its page and line.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)


def _blocks():
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in _BLOCK.finditer(text):
            line = text.count("\n", 0, m.start()) + 2
            yield pytest.param(page, line, m.group(1), id=f"{page.relative_to(ROOT)}:{line}")


def test_pages_have_examples():
    assert any(True for _ in _blocks()), "no ```python block found in the README or docs/"


@pytest.mark.parametrize(("page", "line", "code"), list(_blocks()))
def test_example_runs(page, line, code, monkeypatch):
    monkeypatch.chdir(ROOT)
    exec(compile(code, f"{page.name}:{line}", "exec"), {"__name__": "__docs__"})
