"""Stable hashes of ids: the same string gives the same number on every machine, run and Python."""

from __future__ import annotations

import hashlib


def stable_hash(text: str) -> int:
    """A 64-bit unsigned integer from text (the first 16 hex digits of its SHA-256)."""
    return int(hashlib.sha256(text.encode()).hexdigest()[:16], 16)
