from pipeline.study.timing import StageClock


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_each_stage_runs_until_the_next_starts_even_across_chunks():
    t = FakeClock()
    clock = StageClock(t)
    t.now = 1.0
    clock.feed("Running stage 'synthesize':\n> python -m stages.synthesize\nprogress 10%\r")
    t.now = 61.0
    clock.feed("progress 100%\nRunning st")
    clock.feed("age 'train@full':\n")
    t.now = 181.0
    clock.feed("Use `dvc push` to send your updates to remote storage.")
    t.now = 182.0
    assert clock.finish() == {"stages": {"synthesize": 60.0, "train@full": 121.0}, "total_s": 182.0}


def test_a_no_op_run_times_no_stage():
    clock = StageClock(FakeClock())
    clock.feed("Stage 'synthesize' didn't change, skipping\nData and pipelines are up to date.\n")
    assert clock.finish()["stages"] == {}
