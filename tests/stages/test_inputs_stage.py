"""A real input outside DVC's view (here a GraspXL-layout root given by path) reruns what it feeds when it changes."""

import os
import shutil
import subprocess
import sys

from tests.conftest import ROOT

CONSUMER = """stages:
  inputs:
    cmd: {python} -m stages.inputs ingest.graspxl_root={root}
    always_changed: true
    outs:
      - data/inputs.json
  consume:
    cmd: cp data/inputs.json data/consumed.json
    deps:
      - data/inputs.json
    outs:
      - data/consumed.json
"""


def _dvc(repo, *args) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PATH": f"{os.path.dirname(sys.executable)}:{os.environ['PATH']}"}
    res = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=repo, env=env, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    return res.stdout + res.stderr


def test_a_changed_external_root_reruns_its_consumer_and_an_unchanged_one_does_not(tmp_path):
    repo, root = tmp_path / "repo", tmp_path / "graspxl"
    (root / "mano_dataset_1").mkdir(parents=True)
    (root / "mano_dataset_1" / "mano_1.npy").write_bytes(b"first")
    repo.mkdir()
    shutil.copy(ROOT / "params.yaml", repo / "params.yaml")
    (repo / "dvc.yaml").write_text(CONSUMER.format(python=sys.executable, root=root))
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    _dvc(repo, "init", "-q")
    assert "Running stage 'consume'" in _dvc(repo, "repro")
    assert "Running stage 'consume'" not in _dvc(repo, "repro")
    (root / "mano_dataset_1" / "mano_2.npy").write_bytes(b"second")
    assert "Running stage 'consume'" in _dvc(repo, "repro")
