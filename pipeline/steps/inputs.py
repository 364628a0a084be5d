"""The inputs stage's work: a fingerprint of each real input the params name (the GraspXL and YCB roots, the MANO
file, your meshes), which DVC does not see, so that a changed dataset reruns the stages it feeds."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def fingerprint(path: Path) -> dict:
    """Count, bytes and one digest of every regular file's relative path, size and modification time under path
    (or of path itself); links are not followed."""
    if not path.exists():
        return {"path": str(path), "missing": True}
    root = path.resolve()
    files = [root] if root.is_file() else sorted(
        Path(folder, name) for folder, _, names in os.walk(root) for name in names)
    digest, count, total = hashlib.sha256(), 0, 0
    for f in files:
        info = f.lstat()
        if not f.is_file() or f.is_symlink():
            continue
        name = f.name if f == root else f.relative_to(root).as_posix()
        digest.update(f"{name}\0{info.st_size}\0{info.st_mtime_ns}\n".encode())
        count, total = count + 1, total + info.st_size
    return {"path": str(root), "files": count, "bytes": total, "sha256": digest.hexdigest()}


def input_manifest(named: dict[str, str], tracked: set[Path]) -> dict[str, dict]:
    """The fingerprint of each named input path (params key -> path); empty ones are left out, and paths DVC
    already tracks as another stage's output (tracked) are only named."""
    out = {}
    for key, value in sorted(named.items()):
        if not value:
            continue
        path = Path(value)
        out[key] = {"path": value, "tracked_by_dvc": True} if path in tracked else fingerprint(path)
    return out


def summary(manifest: dict[str, dict]) -> str:
    """One phrase per input of a manifest: its file count, or that DVC tracks it, or that it is missing."""
    def state(v: dict) -> str:
        return "missing" if v.get("missing") else "tracked by DVC" if v.get("tracked_by_dvc") else f"{v['files']} files"
    return ", ".join(f"{k} ({state(v)})" for k, v in manifest.items()) or "none named"
