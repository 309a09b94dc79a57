"""GraspReach-v0 task logic (the generic env contracts are in test_env_contracts.py)."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the ids)

ENV_ID = "srl_gym/GraspReach-v0"


def test_spaces_do_not_depend_on_the_design():
    a = gym.make(ENV_ID, design="huo2025_optimal")
    b = gym.make(ENV_ID, design=[0.6, 0.6, 0.6, 0.6, -0.5])
    assert a.observation_space == b.observation_space and a.action_space == b.action_space


def test_gripper_holds_only_what_it_touches():
    """Full pressure far from the object does not move it (adhesion needs contact: no teleporting)."""
    env = gym.make(ENV_ID)
    env.reset(seed=2)
    u = env.unwrapped
    start = u.object_position().copy()
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 1.0], dtype=np.float32))
    assert info["distance"] > 0.1
    np.testing.assert_allclose(u.object_position(), start, atol=5e-3)  # settles 2 mm
    assert not info["is_success"]


def _success_rate(n: int) -> float:
    from agents.scripted import IKGraspAgent

    env = gym.make(ENV_ID)
    agent = IKGraspAgent(env)
    wins = 0
    for ep in range(n):
        obs, _ = env.reset(seed=ep)
        agent.reset()
        while True:
            a, _ = agent.predict(obs)
            obs, _, term, trunc, info = env.step(a)
            if term or trunc:
                break
        wins += info["is_success"]
    return wins / n


def test_scripted_agent_grasps_quick():
    assert _success_rate(10) >= 0.7


@pytest.mark.slow
def test_scripted_agent_success_rate_100_episodes():
    """Issue #5: the scripted IK agent grasps with >= 90 % success on the optimal design (100 seeds)."""
    assert _success_rate(100) >= 0.9


def test_depth_frames():
    env = gym.make(ENV_ID, render_mode="depth_array", width=32, height=32)
    env.reset(seed=0)
    depth = env.render()
    assert depth.shape == (32, 32) and np.isfinite(depth).all()


@pytest.mark.parametrize("seed", [0, 1])
def test_ik_controller_moves_the_limb_smoothly(seed):
    """The IK controller's computed torque uses the SRL block of the inertia: no full-range swing of a joint's action
    from one step to the next and joint speeds below 3 rad/s (its set point moves at 1.2 rad/s). With per-joint
    (diagonal) gains the shoulder-elbow mode flipped between -1 and +1 every step at ~23 rad/s for the first second."""
    from agents.scripted import IKGraspAgent

    env = gym.make("srl_gym/GraspReach-v0")
    obs, _ = env.reset(seed=seed)
    agent = IKGraspAgent(env)
    actions, speeds = [], []
    for _ in range(150):
        a = agent.predict(obs)[0]
        obs, _, term, trunc, _ = env.step(a)
        actions.append(a[:4])
        speeds.append(np.abs(env.unwrapped.physics.srl.qd).max())
        if term or trunc:
            break
    assert int((np.abs(np.diff(np.array(actions), axis=0)) > 1.0).sum()) == 0
    assert max(speeds) < 3.0
