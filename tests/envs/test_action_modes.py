"""Action modes (DESIGN.md decision 11): the PD loop reaches commanded postures, ee_delta moves the end effector the
commanded way, the torques stay within the motors' peaks, bad modes fail clearly."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401


def _hold(env, a, steps):
    peak = env.unwrapped.physics.srl.peak if env.unwrapped.physics.srl is not None else None
    worst = 0.0
    for _ in range(steps):
        env.step(a)
        worst = max(worst, float(np.max(np.abs(env.unwrapped.physics.srl.torque) / peak)))
    return worst


@pytest.mark.parametrize("env_id, n_joints", [("srl_gym/GraspReach-v0", 4)])
def test_joint_pd_reaches_the_commanded_posture_within_the_peak_torques(env_id, n_joints):
    env = gym.make(env_id, action_mode="joint_pd")
    env.reset(seed=0)
    u = env.unwrapped
    q0 = u.physics.srl.q.copy()
    target = q0 + np.array([0.3, -0.2, 0.25, 0.2][:n_joints])  # a nearby posture inside the ranges
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    a[:n_joints] = u.actuation.normalized_targets(target)
    worst = _hold(env, a, 150)
    np.testing.assert_allclose(u.physics.srl.q, target, atol=0.03)
    assert worst <= 1.0 + 1e-9
    np.testing.assert_allclose(u.actuation.targets(a[:n_joints]), target, atol=1e-6)  # float32 actions


def test_ee_delta_moves_the_gripper_tip_the_commanded_way():
    env = gym.make("srl_gym/GraspReach-v0", action_mode="ee_delta", ee_step=0.01)
    assert env.action_space.shape == (4,)
    env.reset(seed=0)
    u = env.unwrapped
    tip = u.actuation.end_effector.position().copy()
    for direction in (np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0])):
        start = u.actuation.end_effector.position().copy()
        a = np.append(direction, -1.0).astype(np.float32)
        _hold(env, a, 15)  # 15 steps x 1 cm goal moves
        _hold(env, np.array([0, 0, 0, -1], np.float32), 40)  # settle on the goal
        moved = u.actuation.end_effector.position() - start
        assert moved @ direction > 0.10, moved  # most of the 15 cm along the command
        assert np.linalg.norm(moved - (moved @ direction) * direction) < 0.03  # little sideways
    # the analytic tip (pelvis frame) is MuJoCo's gripper site
    np.testing.assert_allclose(u.actuation.end_effector.position() + np.array([0, 0, u.human.pelvis_height]),
                               u.physics.ee_position(), atol=2e-3)
    assert np.linalg.norm(tip - u.actuation.end_effector.position()) > 0.1


def test_ee_delta_on_welibot_follows_the_cuff_goal():
    env = gym.make("srl_gym/WELiBotAssist-v0", action_mode="ee_delta", ee_step=0.004, torque_noise=0.0)
    env.reset(seed=0)
    u = env.unwrapped
    start = u.cuff_position().copy()
    _hold(env, np.array([0.0, 0.0, 1.0], np.float32), 10)
    _hold(env, np.zeros(3, np.float32), 40)
    moved = u.cuff_position() - start
    assert moved[2] > 0.025 and abs(moved[0]) < 0.01 and abs(moved[1]) < 0.01


@pytest.mark.parametrize("env_id, mode", [("srl_gym/Bracing-v0", "joint_pd"), ("srl_gym/GraspReach-v0", "cartesian")])
def test_unsupported_action_modes_fail_clearly(env_id, mode):
    with pytest.raises(ValueError, match="action_mode must be one of"):
        gym.make(env_id, action_mode=mode)


def test_scripted_controllers_command_joint_pd_and_refuse_what_they_cannot():
    from srl_gym.policy import scripted_controller

    env = gym.make("srl_gym/WELiBotAssist-v0", action_mode="joint_pd")  # the paper's PD gains in the servo loop
    ctrl = scripted_controller(env)
    obs, _ = env.reset(seed=0)
    for _ in range(250):
        obs, r, term, trunc, info = env.step(ctrl.predict(obs)[0])
    assert info["is_success"] and info["tracking_rms"] < 0.004

    env = gym.make("srl_gym/GaitFollow-v0", action_mode="joint_pd")
    ctrl = scripted_controller(env)
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        obs, r, term, trunc, info = env.step(ctrl.predict(obs)[0])
    assert not info["fallen"] and info["stance_overlap"] > 0.7
    with pytest.raises(ValueError, match="action_mode"):
        scripted_controller(gym.make("srl_gym/SitToStand-v0", action_mode="joint_pd"))
