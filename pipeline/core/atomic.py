"""Atomic writes: a file to a temporary sibling, then renamed over the target; a stage's whole output set to a
temporary sibling folder, then swapped in."""

from __future__ import annotations

import ctypes
import io
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from PIL import Image


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes(path: Path, data: bytes) -> None:
    """Write data to path so readers see either the old file or the whole new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    """Write UTF-8 text atomically."""
    write_bytes(path, text.encode("utf-8"))


def png_bytes(image: np.ndarray) -> bytes:
    """Deterministic PNG encoding of an image array (uint8 RGB or labels, uint16 depth)."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def write_png(path: Path, image: np.ndarray) -> None:
    """Write an image array as PNG atomically."""
    write_bytes(path, png_bytes(image))


_RENAME_EXCHANGE = 2  # renameat2 flag: swap two paths in one step


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths atomically (Linux renameat2); False where the system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if not hasattr(libc, "renameat2"):
        return False
    at_cwd = -100
    return libc.renameat2(at_cwd, os.fsencode(a), at_cwd, os.fsencode(b), _RENAME_EXCHANGE) == 0


def _swap_in(staging: Path, final: Path) -> None:
    """Put staging where final is, in one rename where final exists and the system allows; staging then holds
    the old set."""
    if not final.exists():
        os.rename(staging, final)
    elif not _exchange(staging, final):
        old = final.with_name(f".{final.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        os.rename(final, old)
        os.rename(staging, final)
        shutil.rmtree(old, ignore_errors=True)


def check_own_folder(final: Path, names: set[str]) -> None:
    """Raise ValueError when final exists holding anything but names (and temporary files): not a stage's own."""
    if not Path(final).is_dir():
        return
    foreign = sorted(p.name for p in Path(final).iterdir()
                     if p.name not in names and not (p.name.startswith(".") and p.name.endswith(".tmp")))
    if foreign:
        raise ValueError(f"{final} holds {foreign[0]!r}, which this stage does not write: give it an empty or its "
                         "own folder")


@contextmanager
def output_set(final: Path, names: set[str]) -> Iterator[Path]:
    """A fresh sibling folder for a stage's whole output set; when the block succeeds it replaces final in one
    rename, so readers see the complete old set or the complete new one, never a mix. Refuses (check_own_folder)
    a final folder holding anything but the given names; leftovers of killed runs are removed."""
    final = Path(final)
    check_own_folder(final, names)
    final.parent.mkdir(parents=True, exist_ok=True)
    for leftover in final.parent.glob(f".{final.name}.*.tmp"):
        shutil.rmtree(leftover, ignore_errors=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent))
    try:
        os.chmod(staging, 0o777 & ~_umask())
        yield staging
        _swap_in(staging, final)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
