"""The reward asks for what the task's score measures (issue #15): on the same seeded episodes the scripted
controller's return exceeds the zero action's and random actions', on every id."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym.evaluate import ControllerPolicy
from srl_gym.policy import scripted_controller
from srl_gym.registration import ENVS
from srl_gym.rollout import run_episodes


@pytest.mark.parametrize("env_id", list(ENVS))
def test_scripted_out_scores_zero_and_random_actions(env_id):
    env = gym.make(env_id)
    rng = np.random.default_rng(0)
    shape, dtype = env.action_space.shape, env.action_space.dtype
    scripted = run_episodes(env, ControllerPolicy(scripted_controller(env)), 3, 1_000_000)
    zero = run_episodes(env, lambda obs: np.zeros(shape, dtype), 3, 1_000_000)
    rand = run_episodes(env, lambda obs: rng.uniform(-1, 1, shape).astype(dtype), 3, 1_000_000)
    for r_s, r_z, r_r in zip(scripted["returns"], zero["returns"], rand["returns"]):  # episode by episode
        assert r_s > r_z and r_s > r_r, (env_id, scripted["returns"], zero["returns"], rand["returns"])
