import numpy as np
import pyarrow as pa
import torch

from pipeline.core import tables, views
from pipeline.core.views import decode_labels, read_pngs
from pipeline.model.data import crop_box, load_grasp_views, project


def test_projection_with_intrinsics_over_the_image_size():
    K = torch.tensor([[[1.5, 0.0, 0.5], [0.0, 1.5, 0.5], [0.0, 0.0, 1.0]]])
    points = torch.tensor([[[0.0, 0.0, 2.0], [0.2, -0.4, 0.5], [1.0, 1.0, 3.0]]])
    expected = torch.tensor([[[0.5, 0.5], [0.5 + 1.5 * 0.4, 0.5 - 1.5 * 0.8], [1.0, 1.0]]])
    torch.testing.assert_close(project(points, K), expected)


def _one_view(tmp_path, box=(40, 20, 56, 44)) -> pa.Table:
    """A 64 x 64 grasp view: white, a red box where the labels mark hand and object, camera at the origin."""
    x0, y0, x1, y1 = box
    image, mask = np.full((64, 64, 3), 255, np.uint8), np.zeros((64, 64), np.uint8)
    image[y0:y1, x0:x1] = (255, 0, 0)
    mask[y0:y1, x0:x1] = 2
    pngs = {"image": views.rgb_png(image), "depth": views.depth_png(np.zeros((64, 64))),
            "mask": views.labels_png(mask)}
    ids = {"view_id": "v", "kind": "grasp", "object_id": "o", "grasp_id": "g", "split": "train"}
    views.write_images([ids | {k: {"bytes": v, "path": f"o/v_{k}.png"} for k, v in pngs.items()}],
                       tmp_path / "images.parquet")
    row = ids | {"pose_id": None, "images_file": "images.parquet", "width": 64, "height": 64,
                 "intrinsics": [80.0, 80.0, 32.0, 32.0], "camera_to_world": np.eye(4).reshape(16)}
    return tables.build_table(tables.VIEWS, tables.rows_to_columns(tables.VIEWS, [row]))


def test_a_cropped_view_keeps_its_camera_consistent_with_its_pixels(tmp_path):
    table = _one_view(tmp_path)
    mask = read_pngs(table.to_pylist(), tmp_path, "mask")[0]
    assert crop_box(decode_labels(mask), 0.0) == (36.0, 20.0, 24.0)  # 16 x 24 box
    whole = load_grasp_views(table, ["g"], 32, tmp_path)
    crop = load_grasp_views(table, ["g"], 32, tmp_path, crop_margin=0.25)
    point = torch.tensor([[[48.0 - 32, 32.0 - 32, 80.0]]]) / 80  # seen at the box's centre, pixel (48, 32)
    for v, expected in ((whole, (24.0, 16.0)), (crop, (16.0, 16.0))):
        uvw = v.Ks["g"][0] @ point[0, 0]
        np.testing.assert_allclose((uvw[:2] / uvw[2]).numpy(), expected, atol=1e-5)
    red = crop.images["g"][0, :, :, 0] - crop.images["g"][0, :, :, 1]
    assert red[16, 16] > 0.9 and red[1, 1] < 0.1 and red.sum() > 3 * (whole.images["g"][0, :, :, 0]
                                                                      - whole.images["g"][0, :, :, 1]).sum()
