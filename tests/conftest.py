"""Shared paths and helpers of the drake-ballbot test suite."""

from pathlib import Path

import pytest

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
