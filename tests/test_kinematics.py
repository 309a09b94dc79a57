import numpy as np
import pytest

from conftest import random_designs
from srl_gym.design import PRESETS
from srl_gym.human import make_human
from srl_gym.kinematics import (
    current_axes,
    expand_locked,
    forward_kinematics,
    forward_kinematics_se3,
    human_arm_chain,
    human_leg_chain,
    joint_positions,
    point_jacobian,
    single_pose,
    space_jacobian,
    srl_chain,
    srl_lower_ik,
)
from srl_gym.robot import SRLStructure


@pytest.fixture(scope="module")
def human():
    return make_human()


@pytest.fixture(scope="module")
def structure():
    return SRLStructure.load()


def test_zero_configuration_hangs_down(human, structure):
    d = PRESETS["huo2025_optimal"]
    mount = structure.mount_position(human)
    for mode in ("upper", "lower"):
        chain = srl_chain(d, structure, human, mode)
        p = forward_kinematics(chain, np.zeros((1, chain.n_joints)))
        np.testing.assert_allclose(p[0, 0], mount + [0, 0, -1.0], atol=1e-15)
    # the pivot is ~1.0 m above the floor for the default human (Huo §IV-A)
    assert mount[2] + human.pelvis_height == pytest.approx(1.0, abs=0.01)
    assert mount[1] < 0  # right side


def test_known_answer_upper_mode(human, structure):
    """q1 = 90 deg swings the straight limb outward (-y), then q2 = 90 deg turns it forward (+x)."""
    d = PRESETS["huo2025_baseline"]
    chain = srl_chain(d, structure, human, "upper")
    mount = structure.mount_position(human)
    p = forward_kinematics(chain, np.array([[np.pi / 2, 0, 0, 0], [np.pi / 2, np.pi / 2, 0, 0]]))[0]
    np.testing.assert_allclose(p[0], mount + [0, -1.0, 0], atol=1e-12)
    np.testing.assert_allclose(p[1], mount + [0.75, -0.25, 0], atol=1e-12)  # q2 sits l1 = 0.25 out


def test_known_answer_lower_mode(human, structure):
    """q2 = +90 deg points the thigh forward; q3 = -90 deg then points the shank down again."""
    d = PRESETS["huo2025_optimal"]
    chain = srl_chain(d, structure, human, "lower")
    q2 = structure.mount_position(human) + [0, 0, -0.10]
    p = forward_kinematics(chain, np.array([[np.pi / 2, -np.pi / 2]]))[0, 0]
    np.testing.assert_allclose(p, q2 + [0.40, 0, -0.50], atol=1e-12)


def test_batched_equals_per_design_loop(human, structure, rng):
    X = random_designs(rng, 7)
    theta = rng.uniform(-2, 2, size=(7, 30, 4))
    batched = forward_kinematics(srl_chain(X, structure, human, "upper"), theta)
    for i in range(7):
        single = forward_kinematics(srl_chain(X[i : i + 1], structure, human, "upper"), theta[i])
        np.testing.assert_allclose(batched[i], single[0], atol=1e-14)
    # one set of samples broadcast to every design (common random numbers): the matrix-product path
    shared = forward_kinematics(srl_chain(X, structure, human, "upper"), theta[0])
    assert shared.shape == (7, 30, 3)
    rodrigues = forward_kinematics(srl_chain(X, structure, human, "upper"), np.broadcast_to(theta[0], theta.shape))
    np.testing.assert_allclose(shared, rodrigues, atol=1e-14)
    np.testing.assert_allclose(shared[0], batched[0], atol=1e-14)


@pytest.mark.parametrize("mode", ["upper", "lower"])
def test_single_posture_path_equals_batched_kinematics(human, structure, rng, mode):
    """One design at one posture (the IK's and ee_delta's per-step call) takes `single_pose`; it must give the
    batched Rodrigues path's joint points, axes and Jacobian (two postures force the batched path)."""
    for x in random_designs(rng, 5):
        chain = srl_chain(x[None], structure, human, mode)
        theta = rng.uniform(chain.lower, chain.upper, size=(2, chain.n_joints))
        pos, axes = single_pose(chain, theta[0])
        np.testing.assert_allclose(pos, joint_positions(chain, theta)[0, 0], atol=1e-14)
        np.testing.assert_allclose(axes, current_axes(chain, theta)[0, 0], atol=1e-14)
        np.testing.assert_allclose(joint_positions(chain, theta[:1])[0, 0], pos, atol=1e-14)
        np.testing.assert_allclose(point_jacobian(chain, theta[:1])[0, 0], point_jacobian(chain, theta)[0, 0],
                                   atol=1e-14)
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        single_pose(srl_chain(PRESETS["huo2025_optimal"], structure, human, "upper"), np.zeros(3))
    with pytest.raises(ValueError, match="one design"):
        single_pose(srl_chain(random_designs(rng, 2), structure, human, "upper"), np.zeros(4))


def test_se3_matches_points_and_is_a_rotation(human, structure, rng):
    chain = srl_chain(random_designs(rng, 3), structure, human, "upper")
    theta = rng.uniform(-2, 2, size=(25, 4))
    R, p = forward_kinematics_se3(chain, theta)
    np.testing.assert_allclose(p, forward_kinematics(chain, theta))
    np.testing.assert_allclose(R @ R.swapaxes(-1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # the tool point rigidly follows the last frame: p = R_last (tool0 - q4) + q4'
    jp = joint_positions(chain, theta)
    np.testing.assert_allclose(jp[:, :, -1], p)


@pytest.mark.parametrize("mode", ["upper", "lower"])
def test_jacobians_match_finite_differences(human, structure, rng, mode):
    chain = srl_chain(random_designs(rng, 4), structure, human, mode)
    theta = rng.uniform(-1.5, 1.5, size=(4, 10, chain.n_joints))
    J = point_jacobian(chain, theta)
    h = 1e-6
    for k in range(chain.n_joints):
        dt = np.zeros(chain.n_joints)
        dt[k] = h
        fd = (forward_kinematics(chain, theta + dt) - forward_kinematics(chain, theta - dt)) / (2 * h)
        np.testing.assert_allclose(J[..., k], fd, atol=1e-8)
    # spatial Jacobian: point velocity = v + w x p for every column
    Js = space_jacobian(chain, theta)
    p = forward_kinematics(chain, theta)[..., None, :]
    vel = Js[..., :3, :].swapaxes(-1, -2) + np.cross(Js[..., 3:, :].swapaxes(-1, -2), p)
    np.testing.assert_allclose(vel.swapaxes(-1, -2), J, atol=1e-12)


def test_locking_equals_full_chain_with_fixed_angles(human, structure, rng):
    X = random_designs(rng, 5)
    full = srl_chain(X, structure, human, "upper")
    locks = {0: 0.4, 3: -0.7}
    locked = full.lock(locks)
    theta = rng.uniform(-2, 2, size=(5, 12, 2))
    th_full = np.zeros((5, 12, 4))
    th_full[..., 0], th_full[..., 3] = 0.4, -0.7
    th_full[..., 1:3] = theta
    np.testing.assert_allclose(forward_kinematics(locked, theta), forward_kinematics(full, th_full), atol=1e-14)
    np.testing.assert_allclose(expand_locked(structure, "lower", theta)[..., [1, 2]], theta)


def test_lower_ik_round_trip_and_unreachable(human, structure, rng):
    X = random_designs(rng, 20)
    chain = srl_chain(X, structure, human, "lower")
    q_true = np.stack([rng.uniform(0.2, 1.2, 20), rng.uniform(-1.5, -0.2, 20)], -1)
    targets = forward_kinematics(chain, q_true[:, None, :])[:, 0]
    q = srl_lower_ik(X, structure, human, targets, branch=-1)
    np.testing.assert_allclose(q, q_true, atol=1e-9)
    far = srl_lower_ik(X, structure, human, targets + [5.0, 0, 0])
    assert np.isnan(far).all()
    # q2 beyond its range (upper 150 deg): NaN with the ranges, the same angles without them (reach only)
    q_out = np.stack([np.full(20, 2.8), rng.uniform(-1.5, -0.2, 20)], -1)
    assert (q_out[:, 0] > chain.upper[0]).all()
    targets = forward_kinematics(chain, q_out[:, None, :])[:, 0]
    assert np.isnan(srl_lower_ik(X, structure, human, targets, branch=-1)).all()
    np.testing.assert_allclose(srl_lower_ik(X, structure, human, targets, branch=-1, limits=False), q_out, atol=1e-9)
    assert np.isnan(srl_lower_ik(X, structure, human, targets + [5.0, 0, 0], limits=False)).all()


def test_human_chains_zero_pose(human):
    arm = human_arm_chain(human, "right")
    p = forward_kinematics(arm, np.zeros((1, 5)))[0, 0]
    np.testing.assert_allclose(p, human.landmarks["hand_r"])
    arm_t = human_arm_chain(human, "left", include_trunk=True)
    assert arm_t.names[:3] == ("lumbar_flex", "lumbar_bend", "lumbar_rot")
    leg = human_leg_chain(human, "left")
    q = np.array([[np.pi / 2, 0, np.pi / 2, 0]])  # seated: thigh forward, shank down
    p = forward_kinematics(leg, q)[0, 0]
    hip = human.landmarks["hip_l"]
    thigh, shank = human.segments["thigh_l"].length, human.segments["shank_l"].length
    ankle_h = human.dims["ankle_height"]
    np.testing.assert_allclose(p, hip + [thigh, 0, -shank - ankle_h], atol=1e-12)


def test_bad_angle_shapes(human, structure):
    chain = srl_chain(PRESETS["huo2025_optimal"], structure, human, "upper")
    with pytest.raises(ValueError, match=r"shape \(N, 4\)"):
        forward_kinematics(chain, np.zeros((10, 3)))
    with pytest.raises(ValueError, match="free joints"):
        expand_locked(structure, "lower", np.zeros((3, 4)))
