"""The hostile corpus through the ingest stage: every case is one reject row naming its file and reason, nothing
runs, nothing outside the output folder changes, and the good objects come out as they do alone."""

import os
import subprocess
import sys

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from tests.conftest import ROOT
from tests.pipeline.ingest.hostile import GOOD_OBJECTS, GOOD_SEQUENCES, LIMITS, write_good_inputs, write_hostile_corpus


def _snapshot(top, skip) -> dict[str, tuple[int, int, int]]:
    """(mode, size, mtime) of every entry under top but skip, links not followed."""
    out = {}
    for folder, dirs, files in os.walk(top):
        dirs[:] = [d for d in dirs if os.path.join(folder, d) != str(skip)]
        for name in dirs + files:
            info = os.lstat(os.path.join(folder, name))
            out[os.path.join(folder, name)] = (info.st_mode, info.st_size, info.st_mtime_ns)
    return out


# VmHWM is the stage's own peak; ru_maxrss would carry the forking parent's (Linux keeps it over exec)
MEASURED = ("import runpy, sys\nsys.argv = ['stages.ingest'] + sys.argv[1:]\ntry:\n"
            "    runpy.run_module('stages.ingest', run_name='__main__')\nfinally:\n"
            "    peak = [ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')][0]\n"
            "    print('PEAK_KB', peak, file=sys.stderr)\n")


def _ingest(root, ycb, out) -> tuple[dict, int]:
    """The ingest stage's four tables over root and ycb, and its peak memory in kB."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, "-c", MEASURED, f"ingest.graspxl_root={root}", f"ingest.ycb_root={ycb}",
                          f"ingest.out_dir={out}", *(f"ingest.{k}={v}" for k, v in LIMITS.items())],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr[-3000:]
    names = ("objects", "sequences", "grasps", "rejects")
    return {n: pq.read_table(out / f"{n}.parquet") for n in names}, int(res.stderr.split("PEAK_KB")[-1].split()[0])


def test_every_hostile_input_is_one_named_reject_and_the_good_ones_are_untouched(tmp_path):
    root, ycb, out, canary = tmp_path / "root", tmp_path / "ycb", tmp_path / "tables", tmp_path / "canary"
    write_good_inputs(root, ycb)
    alone, _ = _ingest(root, ycb, out)
    cases = write_hostile_corpus(root, ycb, canary)
    assert len({c.name for c in cases}) == len(cases) >= 60
    before = _snapshot(tmp_path, out)
    result, peak_kb = _ingest(root, ycb, out)
    assert peak_kb < 2**20, f"peak RSS {peak_kb / 2**10:.0f} MB"  # the corpus holds files that expand into GBs
    assert not canary.exists(), "a pickle ran code"
    assert _snapshot(tmp_path, out) == before, "ingest changed something outside its output folder"
    rows = result["rejects"].to_pylist()
    for case in cases:
        match = [r for r in rows if (r["kind"], r["item"]) == (case.kind, case.item) and r["file"].endswith(case.file)]
        assert len(match) == 1, (case, [r for r in rows if r["item"] == case.item])
        assert case.reason in match[0]["reason"], (case, match[0]["reason"])
    assert len(rows) == len(cases)
    assert sorted(result["objects"].column("object_id").to_pylist()) == sorted(GOOD_OBJECTS)
    assert result["grasps"].column("sequence_id").to_pylist() == list(GOOD_SEQUENCES)
    assert result["objects"].equals(alone["objects"]) and result["grasps"].equals(alone["grasps"])
    readable = result["sequences"].filter(pc.is_in(result["sequences"]["sequence_id"], pa.array(GOOD_SEQUENCES)))
    assert readable.equals(alone["sequences"])  # the one sequence that never rises is read, with no grasp
