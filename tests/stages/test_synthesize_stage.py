import pyarrow.parquet as pq

from tests.pipeline.ingest.corpus import write_ycb
from tests.stages.test_ingest_stage import run_stage


def test_synthesize_grasps_a_users_ycb_folder(tmp_path):
    write_ycb(tmp_path / "ycb", units_scale=100.0)
    out, report = tmp_path / "out", tmp_path / "report"
    res = run_stage("synthesize", f"synthesize.mesh_root={tmp_path / 'ycb'}", f"synthesize.out_dir={out}",
                    f"synthesize.report_dir={report}", "synthesize.attempts=1", "synthesize.retries=1",
                    "synthesize.steps=80", "synthesize.simulated_check=none")
    assert res.returncode == 0, res.stderr
    objects = sorted(p.name for p in (out / "object_dataset" / "large").iterdir())
    assert objects == ["003_cracker_box", "005_tomato_soup_can", "flat_mug"]
    tries = pq.read_table(report / "grasp_tries.parquet").to_pandas()
    assert set(tries.object_id) <= set(objects) and tries.passed.any()
    assert (report / "contact_sheets" / "003_cracker_box.png").is_file()
    ingested = run_stage("ingest", f"ingest.graspxl_root={out}", f"ingest.out_dir={tmp_path / 'tables'}")
    assert ingested.returncode == 0, ingested.stderr
    extents = pq.read_table(tmp_path / "tables" / "objects.parquet").column("extents").to_pylist()
    assert all(max(e) < 0.3 for e in extents)  # centimetre input came out in metres


def test_refuses_to_overwrite_data_it_did_not_make(tmp_path):
    (tmp_path / "theirs" / "object_dataset").mkdir(parents=True)
    res = run_stage("synthesize", f"synthesize.out_dir={tmp_path / 'theirs'}", f"synthesize.report_dir={tmp_path}")
    assert res.returncode == 1 and "did not generate" in res.stderr
