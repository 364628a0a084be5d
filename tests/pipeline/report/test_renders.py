import io

import numpy as np
import torch
from PIL import Image

from pipeline.report import page, renders


def test_a_turntable_turns_the_camera_about_the_vertical_in_equal_steps():
    turns = renders.turn_about_z(4)
    x = torch.tensor([1.0, 0.0, 0.5, 1.0])
    torch.testing.assert_close(turns @ x, torch.tensor([[1.0, 0, 0.5, 1], [0, 1, 0.5, 1], [-1, 0, 0.5, 1],
                                                        [0, -1, 0.5, 1]]), atol=1e-6, rtol=0)


def test_frames_become_one_looping_animated_png():
    frames = np.random.default_rng(0).random((3, 8, 8, 3))
    with Image.open(io.BytesIO(page.animated_png(frames))) as png:
        assert png.n_frames == 3 and png.info.get("loop") == 0
        png.seek(2)
        assert np.array_equal(np.asarray(png.convert("RGB")), (frames[2] * 255).round().astype(np.uint8))
    assert page.image(frames, "turntable").startswith('<figure><img src="data:image/png;base64,')


def test_a_snapshot_is_lit_on_a_light_background():
    mujoco = renders.mujoco  # imported after pipeline chose MuJoCo's GL backend (pipeline/__init__.py)
    model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body name="object" pos="0 0 0.1"><freejoint/>'
                                           '<geom type="box" size="0.04 0.03 0.05" rgba="0.3 0.3 0.3 1"/></body>'
                                           '</worldbody></mujoco>')
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rgb = renders.snapshot(model, data, 60, 80)
    assert tuple(rgb[0, 0]) == renders.BACKGROUND and rgb[30, 40].mean() > 40  # the box is lit, not black
