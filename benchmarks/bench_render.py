"""Off-screen render throughput at 256x256 with RGB + depth + labels, on this CPU.

Baseline (same run, same views): a naive loop that builds a new scene and renderer for every view.
Run: `python -m benchmarks.bench_render [--views 100]`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh

from pipeline.objects.catalog import generate_object
from pipeline.render.cameras import orbit
from pipeline.render.renderer import OBJECT, Renderer, object_mesh


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--views", type=int, default=100)
    parser.add_argument("--size", type=int, default=256)
    args = parser.parse_args()
    mesh, image = generate_object("mug_003", 0, 256)
    tm = object_mesh(trimesh.Trimesh(mesh.vertices, mesh.faces, process=False), np.array([0.6, 0.5, 0.4]))
    cams = orbit(np.zeros(3), 0.35, args.views)
    renderer = Renderer(args.size, args.size, 40.0)
    renderer.set_mesh(OBJECT, tm)
    renderer.render(cams[0])
    start = time.perf_counter()
    for c2w in cams:
        renderer.render(c2w)
    reused = args.views / (time.perf_counter() - start)
    renderer.close()
    start = time.perf_counter()
    naive_views = max(5, args.views // 5)
    for c2w in cams[:naive_views]:
        fresh = Renderer(args.size, args.size, 40.0)
        fresh.set_mesh(OBJECT, tm)
        fresh.render(c2w)
        fresh.close()
    naive = naive_views / (time.perf_counter() - start)
    print(f"{args.size}x{args.size} RGB+depth+labels: reused scene {reused:.0f} views/s, "
          f"naive rebuild {naive:.1f} views/s, ratio {reused / naive:.1f}x")


if __name__ == "__main__":
    main()
