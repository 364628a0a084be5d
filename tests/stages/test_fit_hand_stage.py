from tests.stages.test_ingest_stage import run_stage


def test_fit_hand_names_a_missing_input_table(tmp_path):
    res = run_stage("fit_hand", f"fit_hand.renders_dir={tmp_path}", f"fit_hand.out_dir={tmp_path / 'out'}")
    assert res.returncode != 0 and "fit_hand failed" in res.stderr and "views.parquet" in res.stderr
