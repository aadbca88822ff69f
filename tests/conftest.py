"""Shared fixtures of the test suite, and the ``slow`` marker.

``slow`` marks the tests that take several seconds each (the reproduction, randomized model sweeps,
convergence studies at fine steps). They run in CI like every other test; ``pytest -m "not slow"`` leaves
them out for a quick local loop.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import fraccrash as fc

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: takes several seconds; runs in CI, deselect with -m 'not slow'")


@pytest.fixture(scope="session")
def examples() -> Path:
    """The repository's example model files."""
    return ROOT / "examples"


@pytest.fixture(scope="session")
def two_rod(examples) -> fc.Model:
    """The paper's two-rod fractional model (Figs. 5a, 6); models are immutable, so one is shared."""
    return fc.load_model(examples / "paper-two-rod-fractional.toml")


@pytest.fixture(scope="session")
def two_rod_classical(examples) -> fc.Model:
    """The paper's two-rod standard Zener model (Fig. 5b)."""
    return fc.load_model(examples / "paper-two-rod-classical.toml")


@pytest.fixture(scope="session")
def one_rod(examples) -> fc.Model:
    """The paper's one-rod fractional model (Fig. 3)."""
    return fc.load_model(examples / "paper-one-rod.toml")
