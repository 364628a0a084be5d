"""Shared fixtures: the project root, the GraspXL example beside the checkout, and the open hand."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GRASPXL_EXAMPLE = ROOT.parent / "shared" / "fixtures" / "graspxl_example"


@pytest.fixture(scope="session")
def graspxl_example() -> Path:
    """The real GraspXL example files (read in place, never copied into the repo)."""
    if not GRASPXL_EXAMPLE.is_dir():
        pytest.skip(f"GraspXL example not found at {GRASPXL_EXAMPLE}")
    return GRASPXL_EXAMPLE


@pytest.fixture(scope="session")
def open_hand():
    from pipeline.hand import load_hand

    return load_hand(None)
