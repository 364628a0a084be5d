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


def split_for(object_id: str, test_fraction: float) -> str:
    """'test' for a stable hash-chosen test_fraction of ids, else 'train'; unaffected by other objects."""
    u = stable_hash(object_id) / 2**64
    return "test" if u < test_fraction else "train"
