"""Shared fixtures: the project root, the GraspXL example and Menagerie's hands beside the checkout, the open
hand, and PlayCanvas's splat-transform from npm."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

import pipeline  # noqa: F401  (chooses MuJoCo's off-screen GL backend before any test module imports mujoco)

ROOT = Path(__file__).resolve().parents[1]
GRASPXL_EXAMPLE = ROOT.parent / "shared" / "fixtures" / "graspxl_example"
MENAGERIE = ROOT.parent / "shared" / "fixtures" / "menagerie"
SPLAT_TRANSFORM = "@playcanvas/splat-transform@2.7.1"


@pytest.fixture(scope="session")
def graspxl_example() -> Path:
    """The real GraspXL example files (read in place, never copied into the repo)."""
    if not GRASPXL_EXAMPLE.is_dir():
        pytest.skip(f"GraspXL example not found at {GRASPXL_EXAMPLE}")
    return GRASPXL_EXAMPLE


@pytest.fixture(scope="session")
def menagerie() -> Path:
    """MuJoCo Menagerie's Shadow and Allegro hands (read in place)."""
    if not (MENAGERIE / "shadow_hand").is_dir():
        pytest.skip(f"Menagerie's hands not found at {MENAGERIE}")
    return MENAGERIE


@pytest.fixture(scope="session")
def open_hand():
    from pipeline.hand import load_hand

    return load_hand(None)


@pytest.fixture(scope="session")
def splat_transform(tmp_path_factory) -> Path:
    """PlayCanvas splat-transform from npm (a tool 3DGS users convert with), installed for the tests."""
    if shutil.which("npm") is None:
        pytest.skip("npm is not installed: the splat-transform round trips need Node.js")
    folder = tmp_path_factory.mktemp("npm")
    subprocess.run(["npm", "install", "--silent", "--no-audit", "--no-fund", "--prefix", str(folder),
                    SPLAT_TRANSFORM], check=True, timeout=300, capture_output=True)
    return folder / "node_modules" / ".bin" / "splat-transform"


@pytest.fixture(scope="module")
def one_object_dataset(tmp_path_factory, open_hand):
    """One generated object with synthesised grasps, ingested: (root, IngestResult)."""
    from pipeline.core.rejects import Rejects
    from pipeline.grasp.optimize import GraspModel
    from pipeline.grasp.synthesize import SynthSettings
    from pipeline.objects.catalog import write_catalog
    from pipeline.steps.ingest import ingest
    from pipeline.steps.synthesize import synthesize_dataset

    root = tmp_path_factory.mktemp("dataset")
    write_catalog(root, 1, seed=0, texture_size=16)
    synthesize_dataset(root, GraspModel(open_hand), SynthSettings(attempts=1), root, Rejects("synthesize"))
    return root, ingest(root, "original", None, "auto", open_hand, 0.005, 0.2, root)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Test files holding slow tests first, each file's tests in their order: parallel workers (setup.sh test)
    start the longest files at once instead of waiting on them at the end."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)
