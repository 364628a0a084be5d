"""Which set an object's items belong to (train, val, test, zero-shot): the rule training, evaluation, fitting
and the report share."""

from __future__ import annotations


def set_of(split: str, object_id: str, zeroshot_family: str, has_ycb: bool) -> str:
    """The set an item of an object's split belongs to: YCB objects (split zeroshot), or without YCB the named
    generated family, are zero-shot; the rest keep their split."""
    family = bool(zeroshot_family) and object_id.startswith(zeroshot_family + "_")
    zero = split == "zeroshot" or (not has_ycb and family)
    return "zeroshot" if zero else split


def sets_of(splits: list[str], object_ids: list[str], zeroshot_family: str, has_ycb: bool | None = None) -> list[str]:
    """set_of for every item (its split and its object's id); YCB counts as present when any split is zeroshot,
    unless has_ycb says otherwise (a caller deciding it from another table)."""
    ycb = "zeroshot" in splits if has_ycb is None else has_ycb
    return [set_of(s, o, zeroshot_family, ycb) for s, o in zip(splits, object_ids, strict=True)]
