"""Ids: which names may serve as one, and stable hashes of them (the same string gives the same number on every
machine, run and Python), with the splits and shards chosen by them."""

from __future__ import annotations

import hashlib
import re

SAFE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")


def is_safe_id(name: str) -> bool:
    """Whether a name can serve as an id, and so as a file or folder name (no separators, spaces or dot-only names)."""
    return bool(SAFE_ID.match(name)) and set(name) != {"."}


def stable_hash(text: str) -> int:
    """A 64-bit unsigned integer from text (the first 16 hex digits of its SHA-256)."""
    return int(hashlib.sha256(text.encode()).hexdigest()[:16], 16)


def split_for(object_id: str, test_fraction: float, val_fraction: float = 0.0) -> str:
    """'test' for a stable hash-chosen test_fraction of ids, 'val' for val_fraction of the others, else 'train';
    unaffected by other objects (the validation objects are carved from what would be training ones)."""
    u = stable_hash(object_id) / 2**64
    if u < test_fraction:
        return "test"
    return "val" if u < test_fraction + val_fraction * (1 - test_fraction) else "train"
