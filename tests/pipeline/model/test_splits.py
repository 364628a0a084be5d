import pyarrow as pa
import pytest

from pipeline.core.sets import set_of
from pipeline.model.splits import first_objects, training_object_count


def test_first_objects_are_nested_and_independent_of_the_input_order():
    ids = [f"box_{i:03d}" for i in range(20)]
    subsets = [first_objects(ids, n) for n in (3, 6, 12, 20)]
    assert all(set(a) < set(b) for a, b in zip(subsets[:-1], subsets[1:], strict=True))
    assert first_objects(list(reversed(ids)), 6) == subsets[1] and sorted(subsets[-1]) == ids


def test_asking_for_more_objects_than_the_split_has_is_named():
    with pytest.raises(ValueError, match="train_objects is 4 but the training split has 3 objects"):
        first_objects(["a", "b", "c"], 4)


def _grasps(rows: list[tuple[str, str]]) -> pa.Table:
    return pa.table({"split": [s for s, _ in rows], "object_id": [o for _, o in rows]})


def test_the_held_out_family_is_zero_shot_unless_ycb_is_there():
    assert set_of("train", "torus_003", "torus", has_ycb=False) == "zeroshot"
    assert set_of("train", "torus_003", "torus", has_ycb=True) == "train"
    assert set_of("zeroshot", "003_cracker_box", "torus", has_ycb=True) == "zeroshot"
    assert set_of("val", "box_001", "", has_ycb=False) == "val"


def test_training_objects_are_counted_as_training_picks_them():
    grasps = _grasps([("train", "box_000"), ("train", "box_000"), ("train", "mug_001"), ("train", "torus_002"),
                      ("val", "box_003"), ("test", "mug_004")])
    assert training_object_count(grasps, "torus") == 2
    assert training_object_count(grasps, "torus", 1) == 1
    assert training_object_count(grasps, "") == 3
