"""Signed distance of hand-sized point batches to an object: open3d's RaycastingScene vs trimesh.

Baseline (same run): trimesh.proximity.signed_distance on the same points and mesh.
Run: `python -m benchmarks.bench_signed_distance`.
"""

from __future__ import annotations

import functools

import numpy as np
import trimesh

from benchmarks.rounds import load_line, medians
from pipeline.grasp.surface import ObjectSurface
from pipeline.objects.catalog import generate_object


def main() -> None:
    rng = np.random.default_rng(0)
    print(load_line(3))
    print(f"{'object':>12} {'faces':>6} {'points':>7} {'open3d ms':>10} {'trimesh ms':>11} {'speed-up':>9} "
          f"{'max |diff| mm':>14}")
    for object_id in ("box_000", "mug_003", "bottle_002"):
        mesh, _ = generate_object(object_id, 0, 16)
        tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        tm.merge_vertices(merge_tex=True, merge_norm=True)
        surface = ObjectSurface(tm.vertices, tm.faces)
        for count in (778, 778 * 8):
            pts = rng.uniform(-0.6, 0.6, (count, 3)) * tm.extents
            seconds = medians({"ours": functools.partial(surface.query, pts),
                               "theirs": functools.partial(trimesh.proximity.signed_distance, tm, pts)}, 3)
            ours, theirs = seconds["ours"], seconds["theirs"]
            diff = np.abs(surface.query(pts)[0] + trimesh.proximity.signed_distance(tm, pts)).max()
            print(f"{object_id:>12} {len(tm.faces):>6} {count:>7} {ours * 1e3:>10.2f} {theirs * 1e3:>11.1f} "
                  f"{theirs / ours:>8.0f}x {diff * 1e3:>14.3f}")


if __name__ == "__main__":
    main()
