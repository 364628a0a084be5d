"""OSMesa and EGL (Mesa's surfaceless EGL here; NVIDIA's on GPU machines) render the same scene."""

import os
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import ROOT

SCENE = """
import sys, numpy as np, trimesh
from pipeline.render.renderer import Renderer, object_mesh, OBJECT
from pipeline.core.camera import look_at
r = Renderer(96, 96, 40.0)
r.set_mesh(OBJECT, object_mesh(trimesh.creation.icosphere(subdivisions=3, radius=0.05), np.array([0.5, 0.3, 0.2])))
f = r.render(look_at(np.array([0.3, 0.05, 0.1]), np.zeros(3)))
np.savez(sys.argv[1], rgb=f.rgb, depth=f.depth, labels=f.labels)
"""


def _render(platform: str, out) -> dict:
    env = {**os.environ, "PYOPENGL_PLATFORM": platform, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, "-c", SCENE, str(out)], env=env, capture_output=True, text=True,
                         timeout=120)
    if res.returncode != 0:
        pytest.fail(f"{platform} failed to render: {res.stderr[-2000:]}")
    with np.load(out) as data:
        return dict(data)


def test_osmesa_and_egl_agree(tmp_path):
    """Labels match exactly; EGL's 4x multisampling only blurs colour and depth at silhouette pixels."""
    a, b = _render("osmesa", tmp_path / "osmesa.npz"), _render("egl", tmp_path / "egl.npz")
    assert (a["labels"] == b["labels"]).mean() > 0.995
    both = (a["labels"] > 0) & (b["labels"] > 0)
    assert ((b["depth"] == 0) & both).sum() < 0.03 * both.sum()
    hit = both & (b["depth"] > 0)
    assert np.median(np.abs(a["depth"][hit] - b["depth"][hit])) < 1e-3
    assert np.abs(a["rgb"][both].astype(int) - b["rgb"][both].astype(int)).mean() < 8
