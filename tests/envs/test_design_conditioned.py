"""srl_gym/DesignConditioned-v0: the normalised design in the observation, random designs per reset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym.design import DESIGN_LB, DESIGN_UB, SRLDesign
from srl_gym.errors import ConfigError
from srl_gym.wrappers import WRAPPER_ID, DesignConditioned

TASKS = ["srl_gym/GraspReach-v0", "srl_gym/SitToStand-v0"]  # in-place rebuild hook / re-created env


def _roll(env, seed, n=40):
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out, designs = [obs], [info.get("design")]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(np.append(obs, r))
        if term or trunc:
            obs, info = env.reset()
            designs.append(info.get("design"))
    return out, designs


@pytest.mark.parametrize("env_id", TASKS)
def test_fixed_design_gives_the_task_episodes_plus_the_normalised_design(env_id):
    d = SRLDesign.from_vector([0.2, 0.35, 0.3, 0.25, 0.1])
    plain, _ = _roll(gym.make(env_id, design=d.to_vector().tolist()), 5)
    wrapped, _ = _roll(gym.make(WRAPPER_ID, env_id=env_id, design=d.to_vector().tolist()), 5)
    norm = (d.to_vector() - DESIGN_LB) / (DESIGN_UB - DESIGN_LB)
    np.testing.assert_array_equal(wrapped[0][:-5], plain[0])  # first observation
    np.testing.assert_array_equal(wrapped[0][-5:], norm)
    for p, w in zip(plain[1:], wrapped[1:]):  # observation + reward of every step
        np.testing.assert_array_equal(w[:-6], p[:-1])
        np.testing.assert_array_equal(w[-6:-1], norm)
        assert w[-1] == p[-1]


@pytest.mark.parametrize("env_id", TASKS)
def test_random_designs_per_reset_are_seeded_and_in_the_space(env_id):
    env = gym.make(WRAPPER_ID, env_id=env_id, randomize_design=True, max_episode_steps=10)
    a, da = _roll(env, 3, n=35)
    b, db = _roll(gym.make(WRAPPER_ID, env_id=env_id, randomize_design=True, max_episode_steps=10), 3, n=35)
    _, dc = _roll(gym.make(WRAPPER_ID, env_id=env_id, randomize_design=True, max_episode_steps=10), 4, n=35)
    assert all(np.array_equal(x, y) for x, y in zip(a, b)) and all(np.array_equal(x, y) for x, y in zip(da, db))
    assert len({tuple(d) for d in da}) == len(da) == 4  # a new design at every reset
    assert not np.array_equal(da[0], dc[0])
    for obs, d in ((a[0], da[0]),):
        assert env.observation_space.contains(obs)
        np.testing.assert_allclose(obs[-5:], (d - DESIGN_LB) / (DESIGN_UB - DESIGN_LB))
    assert np.all((np.array(da) >= DESIGN_LB) & (np.array(da) <= DESIGN_UB))


def test_reset_option_sets_the_design_and_env_checkers_pass():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(WRAPPER_ID, env_id="srl_gym/SitToStand-v0")
    obs, info = env.reset(seed=0, options={"design": "huo2025_baseline"})
    np.testing.assert_array_equal(info["design"], SRLDesign.preset("huo2025_baseline").to_vector())
    assert env.unwrapped.design == SRLDesign.preset("huo2025_baseline") == env.unwrapped.task_env.design
    assert env.spec.id == WRAPPER_ID and env.unwrapped.task_env.spec.id == "srl_gym/SitToStand-v0"
    made = gym.make(WRAPPER_ID, env_id="srl_gym/GraspReach-v0", randomize_design=True)
    check_env(made.unwrapped, skip_render_check=True)
    sb3_check_env(made, warn=True)


@pytest.mark.parametrize("kwargs, words", [
    ({"env_id": "srl_gym/GrasReach-v0"}, ["GrasReach", "srl_gym/GraspReach-v0"]),
    ({"env_id": WRAPPER_ID}, ["cannot wrap itself"]),
    ({"env_id": "srl_gym/GraspReach-v0", "design_in_obs": True}, ["design_in_obs", "wrapper"]),
])
def test_bad_wrapper_arguments_are_named(kwargs, words):
    with pytest.raises(ConfigError) as err:
        gym.make(WRAPPER_ID, **kwargs)
    assert all(w in str(err.value) for w in words)


def test_random_designs_the_task_rejects_are_redrawn(monkeypatch):
    env = DesignConditioned("srl_gym/SitToStand-v0", randomize_design=True)
    real = gym.make

    def picky(env_id, design=None, **kw):  # a task that cannot build designs with l1 > 0.2
        if design is not None and design[0] > 0.2:
            raise ValueError(f"design {design} cannot reach the task")
        return real(env_id, design=design, **kw)

    monkeypatch.setattr(gym, "make", picky)
    designs = [env.reset(seed=s)[1]["design"] for s in range(3)]
    assert all(d[0] <= 0.2 for d in designs)
    monkeypatch.setattr(gym, "make", lambda *a, **k: (_ for _ in ()).throw(ValueError("never")))
    with pytest.raises(ConfigError, match="rejected 100 random designs"):
        env.reset(seed=0)
    assert env.design.to_vector()[0] <= 0.2  # the last accepted design (and its env) is still in place
