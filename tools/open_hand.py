"""`python -m tools.open_hand [--check]`: generate the open hand asset and write the file the package ships
(pipeline/hand/open_hand.npz), so that every machine reads the same arrays; --check exits 1 when the shipped file
was written by another version of the generator or differs from what it generates here beyond rounding."""

from __future__ import annotations

import argparse

import numpy as np

from pipeline.hand.open_asset import SHIPPED, generate_open_asset, shipped_asset, write_shipped

TOLERANCE = 1e-12  # generated with other BLAS kernels, the arrays differ by about 1e-13


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tools.open_hand", description=__doc__)
    parser.add_argument("--check", action="store_true", help="exit 1 when the shipped file is stale")
    args = parser.parse_args(argv)
    asset = generate_open_asset()
    if not args.check:
        write_shipped(asset)
        print(f"wrote {SHIPPED} ({asset.checksum()[:16]})")
        return
    shipped = shipped_asset()
    if shipped is None:
        raise SystemExit(f"stale: {SHIPPED} was written by another version of the generator "
                         "(run python -m tools.open_hand)")
    for key, value in asset.arrays().items():
        if not np.allclose(shipped.arrays()[key], value, rtol=0, atol=TOLERANCE):
            raise SystemExit(f"stale: {SHIPPED}'s {key} differs from the generator's (run python -m tools.open_hand)")
    print(f"{SHIPPED} is the generator's ({shipped.checksum()[:16]})")


if __name__ == "__main__":
    main()
