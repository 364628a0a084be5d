import numpy as np
import pyarrow.parquet as pq
import pytest

from pipeline.core import tables, views


def _rows(count: int, shade: int = 0) -> list[dict]:
    """count view_images rows of 4 x 4 images whose red channel is the row's index (plus shade)."""
    out = []
    for k in range(count):
        rgb = np.zeros((4, 4, 3), np.uint8)
        rgb[..., 0] = (k + shade) % 256
        pngs = {"image": views.rgb_png(rgb), "depth": views.depth_png(np.full((4, 4), 0.25 + k * 1e-3)),
                "mask": views.labels_png(np.full((4, 4), k % 3))}
        view_id = f"o-object-{k:03d}"
        out.append({"view_id": view_id, "kind": "object", "object_id": "o", "grasp_id": None, "split": "train"}
                   | {c: {"bytes": b, "path": f"o/{view_id}_{c}.png"} for c, b in pngs.items()})
    return out


def test_views_come_back_in_the_asked_order_across_row_groups(tmp_path):
    views.write_images(_rows(150), tmp_path / "images.parquet")
    assert pq.ParquetFile(tmp_path / "images.parquet").num_row_groups == 3  # 64 views each
    wanted = [{"view_id": f"o-object-{k:03d}", "images_file": "images.parquet"} for k in (149, 0, 70, 3, 70)]
    reds = [views.decode_rgb(png)[0, 0, 0] for png in views.read_pngs(wanted, tmp_path)]
    assert reds == [149, 0, 70, 3, 70]
    depth = views.decode_depth(views.read_pngs(wanted[:1], tmp_path, "depth")[0])
    np.testing.assert_allclose(depth, 0.25 + 0.149, atol=views.DEPTH_UNIT_M / 2)
    assert views.decode_labels(views.read_pngs(wanted[:1], tmp_path, "mask")[0]).max() == 149 % 3
    assert views.read_images(wanted[:1], tmp_path)[0]["path"] == "o/o-object-149_image.png"


def test_a_rewritten_file_is_read_afresh(tmp_path):
    row = [{"view_id": "o-object-001", "images_file": "images.parquet"}]
    views.write_images(_rows(2), tmp_path / "images.parquet")
    assert views.decode_rgb(views.read_pngs(row, tmp_path)[0])[0, 0, 0] == 1
    views.write_images(_rows(3, shade=10), tmp_path / "images.parquet")
    assert views.decode_rgb(views.read_pngs(row, tmp_path)[0])[0, 0, 0] == 11


def test_missing_views_and_files_are_named(tmp_path):
    views.write_images(_rows(1), tmp_path / "images.parquet")
    with pytest.raises(KeyError, match="images.parquet: no view 'o-object-007'"):
        views.read_pngs([{"view_id": "o-object-007", "images_file": "images.parquet"}], tmp_path)
    with pytest.raises(FileNotFoundError, match="other.parquet"):
        views.read_pngs([{"view_id": "o-object-000", "images_file": "other.parquet"}], tmp_path)
    with pytest.raises(ValueError, match="no image column 'normals'"):
        views.read_pngs([], tmp_path, "normals")


def test_the_file_names_its_image_columns_for_hugging_face(tmp_path):
    views.write_images(_rows(1), tmp_path / "images.parquet")
    schema = pq.read_schema(tmp_path / "images.parquet")
    assert schema.metadata[b"huggingface"].decode() == tables.HF_IMAGE_FEATURES
    assert schema.field("image").type == tables.png_struct()


def test_images_of_another_size_than_the_views_table_says_are_refused(tmp_path):
    views.write_images(_rows(2), tmp_path / "images.parquet")
    row = {"view_id": "o-object-001", "images_file": "images.parquet"}
    assert views.png_size(views.read_pngs([row], tmp_path)[0]) == (4, 4)
    assert len(views.read_pngs([row | {"width": 4, "height": 4}], tmp_path, "mask")) == 1
    with pytest.raises(ValueError, match=r"images.parquet: view 'o-object-001' is 4x4 px, its views table says 8x8"):
        views.read_pngs([row | {"width": 8, "height": 8}], tmp_path, "depth")
