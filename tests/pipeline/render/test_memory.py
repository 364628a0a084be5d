import numpy as np
import trimesh

from pipeline.render.cameras import orbit
from pipeline.render.renderer import OBJECT, Renderer, object_mesh


def _rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * 4096 / 2**20


def test_memory_stays_flat_over_fifty_objects():
    renderer = Renderer(64, 64, 40.0)
    cams = orbit(np.zeros(3), 0.3, 3)
    usage = []
    for i in range(50):
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.03 + 0.0005 * i)
        renderer.set_mesh(OBJECT, object_mesh(mesh, np.array([0.2 + 0.01 * i, 0.5, 0.4])))
        for c2w in cams:
            renderer.render(c2w)
        usage.append(_rss_mb())
    renderer.close()
    assert usage[-1] - usage[9] < 40, f"resident memory grew {usage[-1] - usage[9]:.1f} MB over 40 objects"
