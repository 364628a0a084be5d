"""Which set an object's items belong to (train, val, test, zero-shot): the rule training, evaluation, fitting
and the report share."""

from __future__ import annotations


def set_of(split: str, object_id: str, zeroshot_family: str, has_ycb: bool) -> str:
    """The set an item of an object's split belongs to: YCB objects (split zeroshot), or without YCB the named
    generated family, are zero-shot; the rest keep their split."""
    family = bool(zeroshot_family) and object_id.startswith(zeroshot_family + "_")
    zero = split == "zeroshot" or (not has_ycb and family)
    return "zeroshot" if zero else split
