import pytest

from pipeline.core import executor


def _square(x: int) -> int:
    return x * x


def test_results_keep_the_items_order_in_process_and_in_worker_processes():
    assert executor.map_ordered(_square, range(5)) == [0, 1, 4, 9, 16]
    assert executor.map_ordered(_square, range(5), workers=2) == [0, 1, 4, 9, 16]


def test_an_address_or_the_backend_selects_ray_and_a_bad_backend_is_refused(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert not executor.Compute().uses_ray()
    assert executor.Compute(backend="ray").uses_ray() and executor.Compute(ray_address="10.0.0.1:6379").uses_ray()
    monkeypatch.setenv("RAY_ADDRESS", "auto")
    assert executor.Compute().uses_ray()
    with pytest.raises(ValueError, match="local or ray"):
        executor.configure(executor.Compute(backend="slurm"))
