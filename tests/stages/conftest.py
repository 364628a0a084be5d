"""The stage tests' shared input: two generated objects, synthesised and ingested once by the stages
themselves (each test writes its own outputs elsewhere)."""

import pytest

from tests.stages.test_ingest_stage import run_stage


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory):
    """A folder holding emb/ (synthesize: two objects, one attempt, no simulated check) and tables/ (ingest)."""
    root = tmp_path_factory.mktemp("small_dataset")
    for name, *overrides in [("synthesize", f"synthesize.out_dir={root / 'emb'}",
                              f"synthesize.report_dir={root / 'rep'}", "synthesize.num_objects=2",
                              "synthesize.attempts=1", "synthesize.texture_size=16",
                              "synthesize.simulated_check=none"),
                             ("ingest", f"ingest.graspxl_root={root / 'emb'}", f"ingest.out_dir={root / 'tables'}")]:
        res = run_stage(name, *overrides)
        assert res.returncode == 0, res.stderr
    return root
