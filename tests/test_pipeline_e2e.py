"""The whole `dvc repro`, at tiny sizes, in a temporary copy of the project; then every documented command."""

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import datasets
import mujoco
import pyarrow.parquet as pq
import pytest
import yaml

from pipeline.model.splits import first_objects
from tests.conftest import MENAGERIE, ROOT
from tests.pipeline.report.test_page import external_loads
from tests.test_docs import blocks, commands

TINY = {"synthesize": {"num_objects": 3, "texture_size": 32, "attempts": 2, "retries": 1, "steps": 120},
        "render": {"size": 32, "object_views": 4, "heldout_every": 4, "grasp_views": 1, "hand_poses": 4,
                   "hand_views": 2},
        "fit_objects": {"gaussians": 600, "iterations": 30, "sh_degree": 1},
        "fit_hand": {"per_face": 1, "iterations": 30},
        "ingest": {"test_fraction": 0.7, "val_fraction": 0.0},  # bottle_002 test (validation: tests/pipeline/model)
        "train": {"epochs": 2, "batch_size": 4, "render_size": 16, "photometric_samples": 1, "seeds": [0, 1],
                  "photometric_warmup": 0},  # L_img on in the second epoch
        "compare": {"resamples": 50}, "shards": {"ids": [0, 1]}}
TINY_INPUT = 32  # every variant's input image edge
DOCS_GRASP = "bottle_008/mano_dataset_1/1"  # docs/browse.md's example: a test grasp of the default
DOCS_MENAGERIE = "$HOME/mujoco_menagerie"  # docs/browse.md's Menagerie copy


def _copy_project(dest: Path) -> None:
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=ROOT,
                            capture_output=True, check=True).stdout.decode().split("\0")
    for rel in filter(None, listed):
        src = ROOT / rel
        if src.is_file() and (rel == "data/README.md" or not rel.startswith(("data/", ".dvc/tmp", ".dvc/cache"))):
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)


def _env() -> dict:
    bindir = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}", "DVC_NO_ANALYTICS": "1",
            "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
            "GIT_COMMITTER_EMAIL": "t@t"}


def _run(args, cwd) -> str:
    out = subprocess.run(args, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, f"{args}: {out.stdout}\n{out.stderr}"
    return out.stdout + out.stderr


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[Path, str]:
    """A tiny copy of the project after README's `bash setup.sh repro`, its outputs committed: (root, the log)."""
    if not (Path(sys.prefix) / ".grasplat-installed").is_file():
        pytest.skip(f"{sys.prefix} is not setup.sh's .venv: `bash setup.sh repro` would install into it")
    root = tmp_path_factory.mktemp("tiny")
    _copy_project(root)
    params = yaml.safe_load((root / "params.yaml").read_text())
    for section, values in TINY.items():
        params[section].update(values)
    params["variants"]["small_cnn"] = {**params["variants"]["full"], "backbone": "small",
                                       "train_objects": 1}  # an added entry, on one of the two training objects
    params["variants"] = {name: {**v, "input_size": TINY_INPUT} for name, v in params["variants"].items()}
    (root / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    for lock in ("dvc.lock", "inputs/dvc.lock"):
        (root / lock).unlink(missing_ok=True)
    (root / ".venv").symlink_to(sys.prefix)  # setup.sh finds its environment installed and goes on
    _run(["git", "init", "-q"], root)
    (root / ".git/info/exclude").write_text(".venv\n")
    _commit(root, "tiny")
    log = _run(["bash", "setup.sh", "repro"], root)
    _commit(root, "repro")
    return root, log


def _commit(root: Path, message: str) -> None:
    _run(["git", "add", "-A"], root)
    _run(["git", "commit", "-qm", message], root)


@pytest.mark.slow
def test_dvc_repro_runs_everything_then_skips_everything(tiny):
    tmp_path, first = tiny
    assert f"setup: the report is at {tmp_path}/data/report/index.html" in first
    dvc = [sys.executable, "-m", "dvc"]
    for stage in ("synthesize", "ingest", "render@0", "render@1", "render_merge", "fit_objects@0", "fit_objects@1",
                  "fit_objects_merge", "fit_hand", "train@full", "train@schedule_only", "train@small_cnn",
                  "evaluate@full", "evaluate@no_photometric", "collision", "simulate", "compare", "report"):
        assert f"Running stage '{stage}'" in first
    objects = pq.read_table(tmp_path / "data/tables/objects.parquet")
    assert objects.num_rows == 3 and set(objects.column("source").to_pylist()) == {"embedded"}
    assert sorted(objects.column("split").to_pylist()) == ["test", "train", "train"]
    assert pq.read_table(tmp_path / "data/tables/rejects.parquet").num_rows == 0
    tries = pq.read_table(tmp_path / "data/synth/grasp_tries.parquet")
    grasps = pq.read_table(tmp_path / "data/tables/grasps.parquet")
    assert grasps.num_rows == sum(1 for f in tries.column("sequence_file").to_pylist() if f) > 0
    views = pq.read_table(tmp_path / "data/renders/views.parquet")
    assert views.num_rows == 3 * 4 + (1 + 4) * grasps.num_rows + 4 * 2  # one grasp view, four input views
    splats = pq.read_table(tmp_path / "data/splats/splats.parquet")
    assert splats.column("object_id").to_pylist() == objects.column("object_id").to_pylist()
    assert all((tmp_path / p).is_file() for p in splats.column("ply_path").to_pylist())
    check = pq.read_table(tmp_path / "data/hand_splat/grasp_check.parquet")
    assert check.num_rows == (views.column("kind").to_numpy(zero_copy_only=False) == "grasp").sum()
    assert (tmp_path / "data/hand_splat/hand.ply").is_file()
    metrics = json.loads((tmp_path / "metrics/full.json").read_text())
    assert "EfficientNet-Lite0" in metrics["backbone"] and metrics["seeds"] == [0, 1]
    assert "small CNN" in json.loads((tmp_path / "metrics/small_cnn.json").read_text())["backbone"]
    assert {p.name for p in (tmp_path / "models/full").iterdir()} == {"seed-0", "seed-1"}
    info = json.loads((tmp_path / "models/full/seed-0/info.json").read_text())
    assert info["kept_by"] == "last epoch (no validation split)" and info["train_objects"] == 0
    one = json.loads((tmp_path / "models/small_cnn/seed-0/info.json").read_text())
    train = [g for g in grasps.to_pylist() if g["split"] == "train"]
    first = first_objects(sorted({g["object_id"] for g in train}), 1)
    assert one["train_objects"] == 1 and one["train_grasps"] == sum(g["object_id"] in first for g in train) > 0
    live = json.loads((tmp_path / "dvclive/full/metrics.json").read_text())
    assert {"grad_share", "train"} <= set(live["seed-0"]) and live["seed-0"]["train"]["img"] > 0
    table1 = json.loads((tmp_path / "metrics/table1.json").read_text())
    assert "sentences" in table1 and "learning_curves" in table1
    assert set(table1["variants"]) == {"full", "no_photometric", "schedule_only"}  # small_cnn: on one object
    trials = pq.read_table(tmp_path / "data/trials/trials.parquet")
    predicted = set(pq.read_table(tmp_path / "data/predictions/full.parquet").column("method").to_pylist())
    assert predicted == {"model", "mean", "retrieval"}
    assert set(trials.column("method").to_pylist()) == {"ground_truth"} | predicted
    assert "ground_truth/ground_truth/mano_capsule/all" in json.loads((tmp_path / "metrics/simulate.json").read_text())
    _check_report(tmp_path / "data/report/index.html", objects.num_rows, bool(predicted))
    _check_plots_and_metrics(tmp_path, dvc)
    second = _run(dvc + ["repro"], tmp_path)
    ran = re.findall(r"Running stage '([^']+)'", second)
    assert ran == ["inputs/dvc.yaml:inputs"] and "didn't change, skipping" in second  # fingerprints, then nothing


def _check_report(path: Path, objects: int, predictions: bool) -> None:
    html = path.read_text()
    for anchor in ("dataset", "gallery", "hand", "training", "results", "curve", "simulation"):
        assert f'<section id="{anchor}">' in html
    assert html.count('<div class="object">') == objects and "input image" in html and "ground truth (3DGS)" in html
    assert ("predicted (3DGS)" in html) == predictions
    assert "paper: GraspLAT (ours)" in html and "this run: ground truth (ceiling)" in html and html.count("<svg") >= 3
    assert "softhand: ground_truth/ground_truth" in html  # a MuJoCo snapshot
    assert external_loads(html) == [] and "<script" not in html


def _check_plots_and_metrics(root: Path, dvc: list[str]) -> None:
    assert (root / ".dvc/plots_template.html").is_file()  # committed: a clone shows plots without setup.sh
    _run(dvc + ["plots", "show", "-o", str(root.parent / "plots_out")], root)  # outside the work tree
    page = (root.parent / "plots_out/index.html").read_text()
    markup = re.sub(r"<script[^>]*>.*?</script>", "", page, flags=re.S)
    assert "vegaEmbed(" in page and "<script src" not in page and external_loads(markup) == []
    images = datasets.load_dataset(str(root / "data"), "images", split="train")  # data/README.md's card
    assert isinstance(images.features["image"], datasets.Image) and images[0]["image"].size == (32, 32)
    assert len(datasets.load_dataset(str(root / "data"), "grasps", split="train")) == pq.read_metadata(
        root / "data/tables/grasps.parquet").num_rows
    shown = _run(dvc + ["metrics", "show"], root)
    lines = shown.strip().splitlines()  # Table I: a header, then one row per method (then the study's, if run)
    assert [line.split()[0] for line in lines if line.startswith("metrics/")] == [
        f"metrics/table/{name}.json" for name in ("full", "ground_truth", "mean", "no_photometric", "retrieval",
                                                  "schedule_only")], shown
    assert lines[0].split()[:4] == ["Path", "contact_mano_capsule", "contact_softhand", "hold_mano_capsule"], shown


@pytest.mark.slow
def test_documented_commands_run_on_the_outputs(tiny):
    root, _ = tiny
    grasp = next(g["sequence_id"] for g in pq.read_table(root / "data/tables/grasps.parquet").to_pylist()
                 if g["split"] == "test")
    start = time.time()
    for block in commands():
        if "grasplat_robot_trials" in block.code and not MENAGERIE.is_dir():
            continue  # docs/browse.md's robot-hand trials need Menagerie's hands
        RUNNERS[block.lang](_tiny_grasp(block.code, grasp), root)
    viewer = next(b for b in blocks() if "mujoco.viewer" in b.code)
    scene = Path(re.search(r"--mjcf=(\S+)", _tiny_grasp(viewer.code, grasp)).group(1))
    assert scene.stat().st_mtime >= start and mujoco.MjModel.from_xml_path(str(scene)).nbody > 2
    trials = _run([sys.executable, "-m", "benchmarks.bench_trials", "--frictions", "1.0"], root)  # as listed in docs
    assert "with early exit" in trials, trials
    if MENAGERIE.is_dir():
        robots = _run([sys.executable, "-m", "benchmarks.bench_robot_trials", "--menagerie", str(MENAGERIE)], root)
        assert "compiling per grasp (baseline)" in robots and "allegro" in robots, robots
        shown = pq.read_table("/tmp/grasplat_robot_trials/trials.parquet").column("hand").to_pylist()
        assert {"shadow", "allegro"} <= set(shown)
    assert _run(["git", "status", "--porcelain"], root) == ""  # no documented command edits a tracked file


def _tiny_grasp(code: str, grasp: str) -> str:
    """code with docs/browse.md's example grasp of the default replaced by a test grasp of the tiny run, and its
    Menagerie copy by the shared one."""
    code = code.replace(DOCS_GRASP, grasp).replace(DOCS_GRASP.replace("/", "-"), grasp.replace("/", "-"))
    return code.replace(DOCS_MENAGERIE, str(MENAGERIE))


def _bash(code: str, root: Path) -> None:
    _run(["bash", "-euo", "pipefail", "-c", code], root)


def _python(code: str, root: Path) -> None:
    _run([sys.executable, "-c", code], root)


def _sql(code: str, root: Path) -> None:
    _run([sys.executable, "-c", "import sys, duckdb; duckdb.sql(sys.argv[1]).fetchall()", code], root)


RUNNERS = {"bash": _bash, "python": _python, "sql": _sql}
