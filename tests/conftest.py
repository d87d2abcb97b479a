"""Shared paths and helpers of the drake-ballbot test suite."""

from pathlib import Path

import pytest

from drake_ballbot.core import jit

ROOT = Path(__file__).resolve().parent.parent
DIAGRAMS = ROOT / "diagrams"
MODELS = ROOT / "models"
BALLBOT = ROOT / ".venv" / "bin" / "ballbot"


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def diagrams_dir():
    return DIAGRAMS


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels():
    """Every numba kernel compiled for its declared types before any test
    calls one, as make_controller does before a simulation (a test calling
    a kernel with other types then fails instead of compiling a variant)."""
    jit.compile_kernels()
