"""A generated box with four synthesised grasps, its collision parts, and a trial runner."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def box_grasps(tmp_path_factory, open_hand):
    """(root, IngestResult, parts, MeshDepth) of a generated box with four synthesised grasps."""
    from pipeline.core import meshes
    from pipeline.core.rejects import Rejects
    from pipeline.grasp.optimize import GraspModel
    from pipeline.grasp.synthesize import SynthSettings
    from pipeline.objects.catalog import write_catalog
    from pipeline.sim.collision import DecompositionSettings, decompose
    from pipeline.sim.runner import MeshDepth
    from pipeline.steps.ingest import ingest
    from pipeline.steps.synthesize import synthesize_dataset

    root = tmp_path_factory.mktemp("box")
    write_catalog(root, 1, seed=0, texture_size=16)
    synthesize_dataset(root, GraspModel(open_hand), SynthSettings(attempts=4), root, Rejects("synthesize"))
    t = ingest(root, "original", None, "auto", open_hand, 0.005, 0.2, root)
    mesh = meshes.load_object_mesh(t.objects.to_pylist()[0], Path(root))
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    return root, t, decompose(mesh, DecompositionSettings()).parts, MeshDepth(mesh)
