import pyarrow as pa

from pipeline.splat.objects import ObjectFitSettings
from pipeline.steps.fit_objects import fit_objects


def test_only_the_sets_asked_for_are_fitted_as_training_sees_them(tmp_path):
    ids, splits = ["box_000", "torus_005", "mug_001", "box_002"], ["train", "train", "test", "val"]
    objects = pa.table({"object_id": ids, "split": splits, "mesh_path": [f"{i}.obj" for i in ids]})
    views = pa.table({"kind": pa.array([], pa.string()), "object_id": pa.array([], pa.string())})
    chosen = lambda **kw: fit_objects(objects, views, ObjectFitSettings(), tmp_path, tmp_path, **kw)[1]  # noqa: E731
    # no object has views, so each object chosen is one "no object views" reject and nothing is fitted
    assert chosen(splits=("train", "val"), zeroshot_family="torus").column("item").to_pylist() == ["box_000",
                                                                                                   "box_002"]
    assert chosen(splits=("zeroshot",), zeroshot_family="torus").column("item").to_pylist() == ["torus_005"]
    assert chosen(splits=("train",)).column("item").to_pylist() == ["box_000", "torus_005"]
    assert chosen().num_rows == 4
    assert chosen(grasped={"mug_001", "box_002"}).column("item").to_pylist() == ["box_002", "mug_001"]
