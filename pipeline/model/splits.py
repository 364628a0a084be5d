"""The training objects a variant uses and the nested training subsets of a learning curve (which set an item
belongs to: pipeline.core.sets)."""

from __future__ import annotations

import pyarrow as pa

from pipeline.core.ids import stable_hash
from pipeline.core.sets import sets_of


def training_object_count(grasps: pa.Table, zeroshot_family: str, train_objects: int = 0) -> int:
    """How many objects a variant with train_objects trains on: the training set's objects with a grasp (as
    split_examples picks them), or train_objects of them."""
    ids = grasps.column("object_id").to_pylist()
    sets = sets_of(grasps.column("split").to_pylist(), ids, zeroshot_family)
    count = len({o for o, s in zip(ids, sets, strict=True) if s == "train"})
    return min(train_objects, count) if train_objects else count


def first_objects(object_ids: list[str], count: int) -> list[str]:
    """The first count of object_ids in the order of their stable hash: a smaller count's objects are always among
    a larger one's (nested subsets for a learning curve); ValueError when there are fewer."""
    if count > len(object_ids):
        raise ValueError(f"train_objects is {count} but the training split has {len(object_ids)} objects")
    return sorted(object_ids, key=lambda o: (stable_hash(o), o))[:count]
