"""Off-screen render throughput with RGB + depth + labels, on this CPU.

Baselines (same run, same views, rounds alternating with them, benchmarks.rounds): at 256x256, a naive loop that
builds a new scene and renderer for every view; at the render stage's own setting (128 px out of 2x2 samples),
MuJoCo's renderer drawing the same mesh at the same output size (RGB, depth and segmentation, three passes).
Run: `python -m benchmarks.bench_render [--views 100] [--rounds 3]`.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
import trimesh

from benchmarks.rounds import load_line, medians
from pipeline.objects.catalog import generate_object
from pipeline.render.cameras import orbit
from pipeline.render.renderer import OBJECT, Renderer, object_mesh
from pipeline.render.views import RenderSettings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--views", type=int, default=100)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--stage-size", type=int, default=RenderSettings.size,
                        help="output edge at the stage's setting")
    args = parser.parse_args()
    mesh, image = generate_object("mug_003", 0, 256)
    tm = object_mesh(trimesh.Trimesh(mesh.vertices, mesh.faces, process=False), np.array([0.6, 0.5, 0.4]))
    cams = orbit(np.zeros(3), 0.35, args.views)
    naive_views = max(5, args.views // 5)
    renderer = Renderer(args.size, args.size, 40.0)
    renderer.set_mesh(OBJECT, tm)

    def naive() -> None:
        for c2w in cams[:naive_views]:
            fresh = Renderer(args.size, args.size, 40.0)
            fresh.set_mesh(OBJECT, tm)
            fresh.render(c2w)
            fresh.close()

    seconds = medians({"reused": lambda: [renderer.render(c2w) for c2w in cams], "naive": naive}, args.rounds)
    renderer.close()
    reused, rebuilt = args.views / seconds["reused"], naive_views / seconds["naive"]
    print(load_line(args.rounds))
    print(f"{args.size}x{args.size} RGB+depth+labels: reused scene {reused:.0f} views/s, "
          f"naive rebuild {rebuilt:.1f} views/s, ratio {reused / rebuilt:.1f}x")
    stage_setting(tm, cams, args.stage_size, args.rounds)


def stage_setting(tm: trimesh.Trimesh, cams: np.ndarray, size: int, rounds: int) -> None:
    """Views/s at the render stage's setting against MuJoCo's renderer of the same mesh at the same output size."""
    ours = Renderer(size, size, 40.0, supersample=RenderSettings.supersample)
    ours.set_mesh(OBJECT, tm)
    model = mujoco_scene(tm)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    theirs = mujoco.Renderer(model, size, size)

    def mujoco_views() -> None:
        for c2w in cams:
            camera = free_camera(c2w)
            for depth, segmentation in ((False, False), (True, False), (False, True)):
                theirs.enable_depth_rendering() if depth else theirs.disable_depth_rendering()
                theirs.enable_segmentation_rendering() if segmentation else theirs.disable_segmentation_rendering()
                theirs.update_scene(data, camera=camera)
                theirs.render()

    try:
        seconds = medians({"ours": lambda: [ours.render(c2w) for c2w in cams], "mujoco": mujoco_views}, rounds)
    finally:
        ours.close(), theirs.close()
    rate, baseline = len(cams) / seconds["ours"], len(cams) / seconds["mujoco"]
    s = RenderSettings.supersample
    print(f"{size}x{size} out of {s}x{s} samples, RGB+depth+labels: {rate:.0f} views/s, "
          f"MuJoCo's renderer at {size}x{size} {baseline:.0f} views/s, ratio {rate / baseline:.2f}x")


def mujoco_scene(tm: trimesh.Trimesh) -> mujoco.MjModel:
    """A MuJoCo model holding the mesh as one geom."""
    spec = mujoco.MjSpec()
    spec.add_mesh(name="object", uservert=np.asarray(tm.vertices, np.float32).ravel().tolist(),
                  userface=np.asarray(tm.faces, np.int32).ravel().tolist())
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="object", rgba=[0.6, 0.5, 0.4, 1])
    spec.visual.global_.offwidth = spec.visual.global_.offheight = 512
    return spec.compile()


def free_camera(c2w: np.ndarray) -> mujoco.MjvCamera:
    """A free MuJoCo camera at an OpenCV camera-to-world pose [4, 4] looking at the origin."""
    camera = mujoco.MjvCamera()
    eye = c2w[:3, 3]
    camera.lookat[:] = 0.0
    camera.distance = float(np.linalg.norm(eye))
    camera.azimuth = float(np.degrees(np.arctan2(eye[1], eye[0])) + 180.0)
    camera.elevation = float(-np.degrees(np.arcsin(eye[2] / camera.distance)))
    return camera


if __name__ == "__main__":
    main()
