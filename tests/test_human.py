import numpy as np
import pytest

from srl_gym.errors import ConfigError
from srl_gym.human import ARM_JOINTS, LEG_JOINTS, TRUNK_JOINTS, HumanConfig, build_human, make_human


@pytest.fixture(scope="module")
def human():
    return make_human()


def test_defaults_are_the_papers_subjects(human):
    cfg = human.config
    assert (cfg.height, cfg.mass, cfg.sex, cfg.impaired_side) == (1.75, 70.0, "male", "right")
    assert cfg.strength_impaired == cfg.strength_healthy == 1.0


def test_segment_masses_sum_to_body_mass(human):
    assert human.total_segment_mass == pytest.approx(70.0, abs=1e-9)
    heavy = make_human(None, mass=95.0)
    assert heavy.total_segment_mass == pytest.approx(95.0, abs=1e-9)


def test_winter_lengths(human):
    H = 1.75
    assert human.segments["thigh_r"].length == pytest.approx(0.245 * H)
    assert human.segments["shank_l"].length == pytest.approx(0.246 * H)
    assert human.segments["upper_arm_r"].length == pytest.approx(0.186 * H)
    assert human.segments["thigh_r"].mass == pytest.approx(0.100 * 70)
    # standing: the soles are on the floor, the shoulders at Winter's 0.818 H
    for s in ("r", "l"):
        assert human.landmarks["foot_" + s][2] + human.pelvis_height == pytest.approx(0.0, abs=1e-12)
        assert human.landmarks["shoulder_" + s][2] + human.pelvis_height == pytest.approx(0.818 * H)


def test_whole_body_com_height(human):
    """Standing whole-body CoM equals the one implied by Winter's composite rows: HAT (0.678 M, CoM
    0.626 of trochanter->glenohumeral above the trochanter) and two total legs (0.161 M each, CoM
    0.447 of hip->ankle below the hip): 0.581 H."""
    total = 0.0
    moment = np.zeros(3)
    for name, seg in human.segments.items():
        total += seg.mass
        moment += seg.mass * (human.segment_origin(name) + seg.com)
    com = moment / total
    hat = 0.530 + 0.626 * (0.818 - 0.530)
    legs = 0.530 - 0.447 * (0.530 - 0.039)
    expected = (0.678 * hat + 2 * 0.161 * legs) / (0.678 + 2 * 0.161)
    assert (com[2] + human.pelvis_height) / 1.75 == pytest.approx(expected, abs=0.005)
    assert abs(com[1]) < 1e-12  # left/right symmetric


def test_left_right_mirror(human):
    for base in ARM_JOINTS + LEG_JOINTS:
        r, left = human.joints[base + "_r"], human.joints[base + "_l"]
        np.testing.assert_allclose(left.axis, [-r.axis[0], r.axis[1], -r.axis[2]])
        np.testing.assert_allclose(left.range, r.range)
    for mark in ("hand", "foot", "hip", "shoulder", "toe"):
        a, b = human.landmarks[mark + "_r"], human.landmarks[mark + "_l"]
        np.testing.assert_allclose(a * [1, -1, 1], b)
        assert a[1] < 0  # right side is -y


def test_strength_of_the_impaired_side():
    weak = make_human("hemiparetic_right")
    for base in ARM_JOINTS + LEG_JOINTS:
        r, left = weak.joints[base + "_r"], weak.joints[base + "_l"]
        np.testing.assert_allclose(r.torque_limits, 0.4 * r.mvc)
        np.testing.assert_allclose(left.torque_limits, left.mvc)
    for base in TRUNK_JOINTS:
        j = weak.joints[base]
        np.testing.assert_allclose(j.torque_limits, 0.7 * j.mvc)
    left = make_human(HumanConfig(impaired_side="left", strength_impaired=0.5))
    np.testing.assert_allclose(left.joints["knee_flex_l"].torque_limits, 0.5 * left.joints["knee_flex_l"].mvc)
    np.testing.assert_allclose(left.joints["knee_flex_r"].torque_limits, left.joints["knee_flex_r"].mvc)


def test_mvc_scales_with_mass_and_sex():
    a = make_human(HumanConfig(mass=75.0))
    b = make_human(HumanConfig(mass=60.0, sex="female"))
    np.testing.assert_allclose(a.joints["knee_flex_r"].mvc, [240, 130])  # the table's 75 kg reference
    np.testing.assert_allclose(b.joints["knee_flex_r"].mvc, np.array([240, 130]) * 60 / 75 * 0.65)


def test_ranges_in_radians(human):
    np.testing.assert_allclose(human.joints["knee_flex_r"].range, np.deg2rad([0, 135]))
    for j in human.joints.values():
        assert j.range[0] < j.range[1]
        assert np.linalg.norm(j.axis) == pytest.approx(1.0)


def test_bad_human_inputs():
    with pytest.raises(ConfigError, match="mass = 20.0 kg is outside"):
        HumanConfig(mass=20.0)
    with pytest.raises(ConfigError, match="height = nan"):
        HumanConfig(height=float("nan"))
    with pytest.raises(ConfigError, match="impaired_side"):
        HumanConfig(impaired_side="both")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="overrides"):
        make_human(build_human(), mass=80.0)
