import numpy as np
import pytest
import trimesh

from pipeline.core.camera import look_at, project
from pipeline.render.cameras import fibonacci_directions, intrinsics
from pipeline.render.renderer import HAND, OBJECT, Renderer, object_mesh

SIZE, FOV = 160, 40.0


@pytest.fixture(scope="module")
def renderer():
    r = Renderer(SIZE, SIZE, FOV)
    yield r
    r.close()


def _sphere():
    return trimesh.creation.icosphere(subdivisions=4, radius=0.05)


def test_cameras_project_visible_vertices_onto_the_mask_and_depth(renderer):
    sphere = _sphere()
    renderer.set_mesh(OBJECT, object_mesh(sphere, np.array([0.6, 0.3, 0.2])))
    for direction in fibonacci_directions(5, upper_only=False):
        c2w = look_at(direction * 0.3 + [0.01, -0.02, 0.0], np.array([0.01, 0.0, 0.0]))
        frame = renderer.render(c2w)
        view = c2w[:3, 2]
        visible = sphere.vertex_normals @ -view > 0.3
        px = project(sphere.vertices[visible], c2w, SIZE, SIZE, FOV)
        cols, rows = np.floor(px).astype(int).T
        assert (frame.labels[rows, cols] == OBJECT).mean() > 0.99  # reprojection error under a pixel
        cam_z = (sphere.vertices[visible] - c2w[:3, 3]) @ view
        assert np.median(np.abs(frame.depth[rows, cols] - cam_z)) < 1e-3
    renderer.set_mesh(OBJECT, None)


def test_labels_partition_the_image_and_match_depth(renderer):
    renderer.set_mesh(OBJECT, object_mesh(_sphere(), np.array([0.6, 0.3, 0.2])))
    hand = trimesh.creation.box((0.03, 0.03, 0.03))
    hand.apply_translation([0.0, 0.0, 0.06])
    renderer.set_mesh(HAND, object_mesh(hand, np.array([0.9, 0.7, 0.6])))
    frame = renderer.render(look_at(np.array([0.3, 0.05, 0.1]), np.zeros(3)))
    assert set(np.unique(frame.labels)) == {0, 1, 2}
    np.testing.assert_array_equal(frame.labels == 0, frame.depth == 0)
    assert (frame.rgb[frame.labels == 0] == 255).all()  # white background
    renderer.set_mesh(HAND, None)
    renderer.set_mesh(OBJECT, None)


def test_intrinsics_are_centred():
    fx, fy, cx, cy = intrinsics(200, 100, 40.0)
    assert fx == fy and (cx, cy) == (100, 50)
    assert fy == pytest.approx(50 / np.tan(np.deg2rad(20)))


def test_supersampled_pixels_average_colour_and_vote_labels():
    from pipeline.render.renderer import downsample

    rgb = np.zeros((2, 4, 3), np.uint8)
    rgb[:, :2] = 255  # left pixel: all white; right pixel: half white
    rgb[0, 2:] = 255
    labels = np.array([[0, 0, 1, 2], [0, 0, 1, 2]], np.uint8)  # right pixel: a tie, resolved to the hand
    depth = np.array([[0, 0, 0.5, 0.3], [0, 0, 0.4, 0.6]], np.float32)
    frame = downsample(rgb, depth, labels, 2)
    assert frame.rgb.shape == (1, 2, 3) and frame.rgb[0, 0].tolist() == [255] * 3 and frame.rgb[0, 1, 0] == 128
    assert frame.labels.tolist() == [[0, 2]] and np.allclose(frame.depth, [[0, 0.3]])


def test_the_strided_downsample_equals_the_float_block_mean_and_its_votes():
    from pipeline.render.renderer import downsample

    rng = np.random.default_rng(0)
    for s in (2, 3, 4):  # with 4 samples, a quarter of the means end in exactly .5
        rgb = rng.integers(0, 256, (5 * s, 7 * s, 3), dtype=np.uint8)
        labels = rng.integers(0, 3, (5 * s, 7 * s), dtype=np.uint8)
        depth = rng.uniform(0.1, 1.0, labels.shape).astype(np.float32) * (labels > 0)
        block = lambda a: a.reshape(5, s, 7, s, *a.shape[2:]).swapaxes(1, 2).reshape(5, 7, s * s, *a.shape[2:])  # noqa: E731,B023
        votes = np.stack([(block(labels) == k).sum(-1) for k in range(3)], -1) * 4 + np.arange(3)
        label = votes.argmax(-1)
        near = np.where(block(labels) == label[..., None], block(depth), np.inf).min(-1)
        frame = downsample(rgb, depth, labels, s)
        np.testing.assert_array_equal(frame.rgb, np.round(block(rgb.astype(np.float32)).mean(2)).astype(np.uint8))
        np.testing.assert_array_equal(frame.labels, label)
        np.testing.assert_array_equal(frame.depth, np.where(label > 0, near, 0).astype(np.float32))


def test_one_mesh_is_labelled_where_a_segmentation_pass_covers_it(renderer):
    pr = renderer.pyrender
    for label, mesh in ((OBJECT, _sphere()), (HAND, trimesh.creation.box((0.04, 0.06, 0.03)))):
        renderer.set_mesh(label, object_mesh(mesh, np.array([0.6, 0.3, 0.2])))
        for direction in fibonacci_directions(4, upper_only=False):
            frame = renderer.render(look_at(direction * 0.25, np.zeros(3)))
            colors = {node: np.array([label, 0, 0], np.uint8) for node in renderer.nodes.values()}
            seg, _ = renderer.renderer.render(renderer.scene, flags=pr.RenderFlags.SEG, seg_node_map=colors)
            np.testing.assert_array_equal(frame.labels, seg[..., 0])
        renderer.set_mesh(label, None)


def test_meshes_are_drawn_in_one_order_whatever_their_memory_addresses(renderer):
    box, ball = trimesh.creation.box((0.1, 0.1, 0.1)), trimesh.creation.icosphere(radius=0.05)
    orders = []
    for first, second in ((OBJECT, HAND), (HAND, OBJECT)):
        renderer.set_mesh(first, box)
        renderer.set_mesh(second, ball)
        orders.append([node.label for node in renderer.scene.mesh_nodes])  # the set pyrender draws from
        renderer.set_mesh(OBJECT, None)
        renderer.set_mesh(HAND, None)
    assert orders[0] == orders[1] == sorted(orders[0])
