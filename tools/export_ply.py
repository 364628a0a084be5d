"""`python -m tools.export_ply IN OUT`: a copy of a 3DGS PLY with its colour SH zero-padded to degree 3, for
loaders that assume it (the INRIA reference loads at degree 3 and refuses the objects' degree 2, the hand's 1)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from pipeline.splat.ply import PlyError, Splats, read_ply, write_ply


def pad_sh(splats: Splats, degree: int = 3) -> Splats:
    """splats with SH coefficients up to degree, the added ones zero (the colour is unchanged); ValueError when
    splats already go higher."""
    k = (degree + 1) ** 2
    if splats.sh.shape[1] > k:
        raise ValueError(f"the splats have SH degree {splats.degree}, above {degree}")
    pad = np.zeros((len(splats.sh), k - splats.sh.shape[1], 3), dtype=splats.sh.dtype)
    return dataclasses.replace(splats, sh=np.concatenate([splats.sh, pad], 1))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tools.export_ply", description=__doc__)
    parser.add_argument("source", type=Path, help="a 3DGS PLY (e.g. data/hand_splat/hand.ply)")
    parser.add_argument("out", type=Path, help="the PLY to write")
    parser.add_argument("--degree", type=int, default=3, choices=range(4), help="SH degree to pad to (default 3)")
    args = parser.parse_args(argv)
    try:
        splats = read_ply(args.source)
        write_ply(pad_sh(splats, args.degree), args.out)
    except (OSError, PlyError, ValueError) as exc:
        parser.exit(1, f"export_ply failed: {exc}\n")
    print(f"{args.out}: {len(splats.means)} Gaussians, SH degree {splats.degree} -> {args.degree}")


if __name__ == "__main__":
    main()
