import numpy as np
import pytest
import torch

from pipeline.model.backbone import Frozen, SmallBackbone, build_backbone
from pipeline.model.checkpoints import CheckpointError
from pipeline.model.efficientnet import EfficientNetLite0, load_lite0, wheel_checkpoint
from tests.conftest import ROOT

YCB = ROOT.parent / "shared" / "fixtures" / "ycb_google16k"
POWER_DRILL = 740  # ImageNet's "power drill"


def test_the_small_cnn_trains_and_lite0_is_frozen_at_the_stride_asked():
    small, choice = build_backbone("small", None, stride=7)
    assert isinstance(small, SmallBackbone) and choice.kind == "small" and not choice.frozen
    assert small(torch.rand(1, 3, 128, 128)).shape == (1, 16, 16, 64)
    for stride, cells in ((7, 16), (14, 8)):
        lite, choice = build_backbone("pretrained", None, stride=stride)
        assert isinstance(lite, Frozen) and choice.kind == "lite0" and choice.frozen
        assert lite(torch.rand(1, 3, 128, 128)).shape == (1, cells, cells, 1280)
        assert not any(p.requires_grad for p in lite.parameters()) and not lite.train().net.training
    with pytest.raises(ValueError, match="pretrained, small"):
        build_backbone("resnet", None, 7)


def test_the_wheels_weights_load_key_for_key_and_a_foreign_file_is_refused(tmp_path):
    state = torch.load(wheel_checkpoint(), map_location="cpu", weights_only=True)
    model = load_lite0(wheel_checkpoint(), 32)
    assert set(model.state_dict()) == {k for k in state if not k.startswith("_fc.")}
    torch.save({"_conv_stem.weight": torch.zeros(1)}, tmp_path / "other.pth")
    with pytest.raises(CheckpointError, match="not EfficientNet-Lite0's layout"):
        load_lite0(tmp_path / "other.pth", 32)
    (tmp_path / "junk.pth").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a loadable checkpoint"):
        load_lite0(tmp_path / "junk.pth", 32)


def test_tensorflow_same_padding_keeps_ceil_of_the_size_over_the_stride():
    net = EfficientNetLite0(32)
    assert net(torch.rand(1, 3, 97, 130)).shape[-2:] == (4, 5)  # ceil(97 / 32), ceil(130 / 32)


@pytest.mark.skipif(not (YCB / "035_power_drill").is_dir(), reason="the YCB fixture is not beside the checkout")
def test_imagenet_weights_recognise_a_rendered_power_drill():
    """The whole stack (layout, SAME padding, normalisation, weights) is right if the classifier the wheel ships
    names a render of the real YCB power drill."""
    from pipeline.core import camera, meshes
    from pipeline.model.backbone import LITE0_MEAN, LITE0_STD
    from pipeline.render.renderer import OBJECT, Renderer, object_mesh

    info = meshes.load_mesh(YCB / "035_power_drill" / "google_16k" / "textured.obj", "drill")
    mesh = info.mesh.copy()
    mesh.apply_translation(-(mesh.vertices.max(0) + mesh.vertices.min(0)) / 2)
    renderer = Renderer(224, 224, 40.0, supersample=2)
    try:
        renderer.set_mesh(OBJECT, object_mesh(mesh, info.base_color))
        eye = np.array([0.0, -1.0, 0.6]) / np.linalg.norm([0.0, -1.0, 0.6])
        radius = camera.distance_for_fov(camera.bounding_radius(np.asarray(mesh.vertices)), 40.0, 0.9)
        rgb = renderer.render(camera.look_at(eye * radius, np.zeros(3))).rgb
    finally:
        renderer.close()
    state = torch.load(wheel_checkpoint(), map_location="cpu", weights_only=True)
    x = (torch.as_tensor(rgb, dtype=torch.float32).permute(2, 0, 1) / 255 - torch.tensor(LITE0_MEAN)[:, None, None])
    x = x / torch.tensor(LITE0_STD)[:, None, None]
    with torch.no_grad():
        logits = load_lite0(wheel_checkpoint(), 32)(x[None]).mean((2, 3)) @ state["_fc.weight"].T + state["_fc.bias"]
    assert int(logits.argmax()) == POWER_DRILL and float(torch.softmax(logits, 1)[0, POWER_DRILL]) > 0.5
