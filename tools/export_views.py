"""`python -m tools.export_views OUT`: the rendered views as loose PNG files, for people who want files."""

from __future__ import annotations

import argparse
from pathlib import Path, PurePosixPath

from tqdm import tqdm

from pipeline.core import atomic, tables
from pipeline.core.views import ROW_GROUP_VIEWS, read_images

DEFAULT_VIEWS = Path("data/renders/views.parquet")


def safe_name(name: str) -> PurePosixPath:
    """A stored PNG name as a relative path inside the export folder; raises ValueError on one that leaves it."""
    path = PurePosixPath(name)
    if not name or path.is_absolute() or ".." in path.parts or "\\" in name:
        raise ValueError(f"unsafe image name {name!r}: it must be a relative path inside the export folder")
    return path


def export_pngs(rows: list[dict], base: Path, out: Path, columns: tuple[str, ...] = tables.IMAGE_COLUMNS,
                progress: bool = True) -> int:
    """Write the PNGs in columns of views-table rows as out/<object or hand>/<view>_{rgb,depth,mask}.png, the
    names stored beside them; returns the number of files written."""
    written = 0
    for start in tqdm(range(0, len(rows), ROW_GROUP_VIEWS), desc="export", unit="batch", disable=not progress):
        batch = rows[start:start + ROW_GROUP_VIEWS]
        for column in columns:
            for png in read_images(batch, base, column):
                atomic.write_bytes(out / safe_name(png["path"]), png["bytes"])
                written += 1
    return written


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tools.export_views", description=__doc__)
    parser.add_argument("out", type=Path, help="folder to write into (created)")
    parser.add_argument("--views", type=Path, default=DEFAULT_VIEWS, help=f"views table (default {DEFAULT_VIEWS})")
    parser.add_argument("--kind", action="append", help="only views of this kind (object, hand, grasp, input, "
                        "input_aug); repeatable")
    parser.add_argument("--object", action="append", help="only views of this object id; repeatable")
    parser.add_argument("--column", action="append", choices=tables.IMAGE_COLUMNS,
                        help="only these images (image = RGB, depth, mask); repeatable; default all three")
    args = parser.parse_args(argv)
    try:
        rows = [r for r in tables.read_table(args.views).to_pylist()
                if (not args.kind or r["kind"] in args.kind) and (not args.object or r["object_id"] in args.object)]
        count = export_pngs(rows, Path.cwd(), args.out, tuple(args.column or tables.IMAGE_COLUMNS))
    except (OSError, KeyError, ValueError) as exc:
        raise SystemExit(f"export failed: {exc}") from None
    print(f"export: {count} PNG files of {len(rows)} views -> {args.out}")


if __name__ == "__main__":
    main()
