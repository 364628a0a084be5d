import pytest

from pipeline.model.experiment import first_objects


def test_first_objects_are_nested_and_independent_of_the_input_order():
    ids = [f"box_{i:03d}" for i in range(20)]
    subsets = [first_objects(ids, n) for n in (3, 6, 12, 20)]
    assert all(set(a) < set(b) for a, b in zip(subsets[:-1], subsets[1:], strict=True))
    assert first_objects(list(reversed(ids)), 6) == subsets[1] and sorted(subsets[-1]) == ids


def test_asking_for_more_objects_than_the_split_has_is_named():
    with pytest.raises(ValueError, match="train_objects is 4 but the training split has 3 objects"):
        first_objects(["a", "b", "c"], 4)
