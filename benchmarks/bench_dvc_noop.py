"""A no-op `dvc repro` on generated DVC projects: what stages, code folders, files and params reads cost DVC.

Baseline (same run): a project of the study's shape: 36 stages (the study has 35) and the always-changed `inputs`
stage, each stage depending on 10 code folders, on the outputs of up to 4 earlier stages (folders of 40 files)
and on its section of a 280-line params.yaml (the study's has 285). Each variant changes one thing (fewer
stages, JSON params, no code folders, one file per output); the last changes all four, and the floor is the
`inputs` stage alone. No command runs but `inputs`: every stage is recorded with `dvc commit`, then `dvc repro`
is timed in rounds that visit every project once each.
Run: `python -m benchmarks.bench_dvc_noop` (about 5 minutes).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from benchmarks.rounds import load_line


@dataclass(frozen=True)
class Shape:
    """One generated project: its stage count, code folders per stage, files per output, params format."""
    name: str
    stages: int
    code_deps: int = 10
    files: int = 40
    params: str = "yaml"


def shapes(stages: int) -> tuple[Shape, ...]:
    """The baseline of that many stages (besides inputs), the variants, and the floor."""
    base = Shape("study-shaped (baseline)", stages=stages)
    fewer = replace(base, name=f"{stages * 4 // 9 + 1} stages", stages=stages * 4 // 9)
    return (base, fewer, replace(base, name="params.json", params="json"),
            replace(base, name="no code folders", code_deps=0), replace(base, name="one file per output", files=1),
            replace(fewer, name="all four", code_deps=0, files=1, params="json"), Shape("inputs stage only", stages=0))


def dvc(root: Path, *args: str) -> None:
    """Run one dvc command in root with this interpreter's DVC, failing loudly."""
    subprocess.run([sys.executable, "-m", "dvc", *args], cwd=root, check=True, capture_output=True)


def write_params(root: Path, shape: Shape) -> str:
    """A params file of 40 sections of 6 keys (280 lines as YAML, about the study's 285); returns its name."""
    params = {f"s{i:02d}": {f"k{j}": 0.5 * j if j % 2 else f"v{i}-{j}" for j in range(6)} for i in range(40)}
    name = f"params.{shape.params}"
    text = json.dumps(params, indent=1) if shape.params == "json" else yaml.safe_dump(params)
    (root / name).write_text(text)
    return name


def write_tree(folder: Path, files: int) -> None:
    """A folder of small distinct files."""
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(files):
        (folder / f"f{k:03d}.bin").write_bytes(f"{folder.name}:{k}\n".encode() * 8)


def stage(i: int, shape: Shape, params_file: str) -> dict:
    """Stage i: code folders, up to four earlier stages' outputs and data/inputs.json in, data/out{i} out."""
    earlier = [f"data/out{j:02d}" for j in range(max(0, i - 4), i)]
    return {"cmd": f"echo stage {i}",
            "deps": ["data/inputs.json", *[f"code/c{c:02d}" for c in range(shape.code_deps)], *earlier],
            "params": [{params_file: [f"s{i % 40:02d}"]}], "outs": [f"data/out{i:02d}"]}


def build(root: Path, shape: Shape) -> None:
    """Generate the project, its code and outputs, and record every stage with dvc commit."""
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    dvc(root, "init", "-q")
    (root / ".dvc" / "config").write_text("[core]\n    analytics = false\n    check_update = false\n")
    params_file = write_params(root, shape)
    for c in range(shape.code_deps):
        write_tree(root / "code" / f"c{c:02d}", 5)
    inputs = {"cmd": f"{sys.executable} -c \"open('data/inputs.json', 'w').write('{{}}')\"",
              "always_changed": True, "outs": ["data/inputs.json"]}
    stages = {"inputs": inputs} | {f"s{i:02d}": stage(i, shape, params_file) for i in range(shape.stages)}
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": stages}, sort_keys=False))
    (root / "data").mkdir()
    (root / "data" / "inputs.json").write_text("{}")
    for i in range(shape.stages):
        write_tree(root / "data" / f"out{i:02d}", shape.files)
    dvc(root, "commit", "-f", "-q")


def noop_seconds(root: Path) -> float:
    """Wall seconds of one no-op `dvc repro` in root."""
    start = time.perf_counter()
    dvc(root, "repro")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--stages", type=int, default=36, help="the baseline's stages besides inputs")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_dvc_") as tmp:
        projects = {shape: Path(tmp, f"p{k}") for k, shape in enumerate(shapes(args.stages))}
        for shape, root in projects.items():
            root.mkdir()
            build(root, shape)
            noop_seconds(root)
        times = {shape: [] for shape in projects}
        for _ in range(args.repeats):  # rounds over every project, so that the machine's drift falls on all alike
            for shape, root in projects.items():
                times[shape].append(noop_seconds(root))
    base = statistics.median(times[next(iter(times))])
    print(load_line(args.repeats))
    print(f"{'project':<26} {'stages':>6} {'median s':>8} {'min s':>6} {'vs baseline':>11}")
    for shape, seconds in times.items():
        median = statistics.median(seconds)
        print(f"{shape.name:<26} {shape.stages + 1:>6} {median:>8.2f} {min(seconds):>6.2f} {median / base:>10.2f}x")


if __name__ == "__main__":
    main()
