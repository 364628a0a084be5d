"""`python -m pipeline.study [--check]`: write the study's generated files (or list the stale ones)."""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.core import atomic
from pipeline.study.config import StudyConfigError, generated, stale


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m pipeline.study", description=__doc__)
    parser.add_argument("--check", action="store_true", help="exit 1 naming the generated files that are stale")
    args, root = parser.parse_args(argv), Path.cwd()
    try:
        if args.check:
            old = stale(root)
            if old:
                raise SystemExit("stale: " + ", ".join(map(str, old)) + " (run python -m pipeline.study)")
            return
        for path, text in generated(root).items():
            atomic.write_text(root / path, text)
            print(f"wrote {path}")
    except (OSError, StudyConfigError) as exc:
        raise SystemExit(f"pipeline.study failed: {exc}") from None


if __name__ == "__main__":
    main()
