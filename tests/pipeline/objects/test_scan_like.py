import numpy as np

from pipeline.grasp.surface import is_closed
from pipeline.objects.catalog import generate_object
from pipeline.objects.scan_like import scan_like


def test_a_scan_like_mesh_is_dense_noisy_and_open_at_its_base():
    clean = generate_object("mug_003", 0, 16)[0]
    scan = scan_like("mug_003", 0)
    assert len(scan.faces) > 5 * len(clean.faces) and not is_closed(scan.faces)
    np.testing.assert_allclose(scan.extents, np.ptp(clean.vertices, axis=0), atol=0.003)
    bottom = scan.bounds[0, 2]
    assert not ((scan.face_normals[:, 2] < -0.9) & (scan.triangles_center[:, 2] < bottom + 0.004)).any()
    again = scan_like("mug_003", 0)
    assert np.array_equal(again.vertices, scan.vertices) and np.array_equal(again.faces, scan.faces)
