from tests.stages.test_ingest_stage import run_stage


def test_the_merge_stage_refuses_an_unknown_stage_missing_shards_and_ids_out_of_order(tmp_path):
    res = run_stage("shards", "simulate")
    assert res.returncode != 0 and "usage: python -m stages.shards {render|fit_objects}" in res.stderr
    res = run_stage("shards", "render", f"shards.dir={tmp_path}", "shards.ids=[0, 1]")
    assert res.returncode != 0 and "shard-0" in res.stderr
    res = run_stage("shards", "render", f"shards.dir={tmp_path}", "shards.ids=[0, 2]")
    assert res.returncode == 2 and "shards.ids must be 0 .. count-1" in res.stderr
