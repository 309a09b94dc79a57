"""Every env renders its full scene: sky, a lit floor, the human and the SRL; the handover is its own scene
(issue 20 item 8; docs/gallery.png is `python -m srl_gym.gallery`)."""

import numpy as np
import pytest

from srl_gym.gallery import frame, gallery
from srl_gym.registration import ENVS


@pytest.fixture(scope="module")
def frames():
    return {i: frame(i, 96, 72, fraction=0.1).astype(float) for i in ENVS}


@pytest.mark.parametrize("env_id", list(ENVS))
def test_scene_has_a_sky_and_a_lit_floor(frames, env_id):
    f = frames[env_id]
    assert f.shape == (72, 96, 3)
    sky, floor = f[:8].mean(axis=(0, 1)), f[-10:].mean()
    assert sky[2] > 100 and sky[2] > sky[0]  # the gradient sky is blue, not the black of an empty background
    assert floor > 60  # the floor under the human is lit
    assert f.std() > 20  # something stands in the scene


def test_handover_is_not_the_grasp_scene(frames):
    a, b = frames["srl_gym/GraspReach-v0"], frames["srl_gym/HumanSRL-Handover-v0"]
    assert np.abs(a - b).mean() > 1.0


def test_gallery_tiles_and_labels():
    sheet = gallery(["srl_gym/Bracing-v0", "srl_gym/SitToStand-v0"], 64, 48, columns=2)
    assert sheet.size == (128, 48)
    px = np.asarray(sheet, float)
    assert not np.array_equal(px[:, :64], px[:, 64:])
