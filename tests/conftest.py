"""Shared fixtures: the reference robot descriptions beside the repository, when present."""

from pathlib import Path

import numpy as np
import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REFERENCE = SHARED / "reference"


@pytest.fixture
def reference_dir():
    """The third-party robot descriptions, or a skip when this checkout has none beside it."""
    if not (REFERENCE / "tesseract" / "support" / "urdf").is_dir():
        pytest.skip(f"reference robot descriptions not found at {REFERENCE}")
    return REFERENCE


@pytest.fixture
def rng():
    return np.random.default_rng(0)
