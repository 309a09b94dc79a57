"""Contracts every srl-gym env id must keep (Gymnasium and SB3 conventions, DESIGN.md decision 4)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym.registration import ENVS

ROOT = Path(__file__).resolve().parents[2]
IDS = list(ENVS)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_and_sb3_check_env(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    sb3_check_env(gym.make(env_id), warn=True)
    assert gym.make("srl_gym:" + env_id).spec.max_episode_steps == ENVS[env_id][1]


def _rollout(env_id, seed, n=200):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        out.append(np.append(obs, r))
        if term or trunc:
            obs, _ = env.reset()
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_determinism_within_and_across_processes(env_id):
    a, b, c = _rollout(env_id, 3), _rollout(env_id, 3), _rollout(env_id, 4)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))
    code = (f"import json, numpy as np, gymnasium as gym, srl_gym\n"
            f"env = gym.make('{env_id}'); obs, _ = env.reset(seed=11); env.action_space.seed(11)\n"
            f"for _ in range(200):\n"
            f"    obs, r, t, tr, i = env.step(env.action_space.sample())\n"
            f"    last = [float(x) for x in obs] + [float(r)]\n"
            f"    if t or tr: obs, _ = env.reset()\n"
            f"print(json.dumps(last))\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    outs = [json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                      env=env, timeout=300).stdout) for _ in range(2)]
    assert outs[0] == outs[1]
    np.testing.assert_array_equal(np.array(outs[0]), _rollout(env_id, 11)[-1])


@pytest.mark.parametrize("env_id", IDS)
def test_reward_is_the_sum_of_its_terms_and_observations_stay_in_space(env_id):
    kwargs = {"srl_gym/GraspReach-v0": {"randomize_design": True, "design_in_obs": True},
              "srl_gym/Bracing-v0": {"randomize_profile": True},
              "srl_gym/WELiBotAssist-v0": {"motion": "random"},
              "srl_gym/SitToStand-v0": {"strength": 0.5},
              "srl_gym/GaitFollow-v0": {"strength": 0.5, "gait": "third_leg"},
              "srl_gym/HumanSRL-SitToStand-v0": {"human_policy": "noisy", "strength": 0.5},
              "srl_gym/HumanSRL-Gait-v0": {"human_policy": "delayed", "gait": "third_leg"},
              "srl_gym/HumanSRL-Handover-v0": {"human_policy": "noisy", "randomize_design": True,
                                              "design_in_obs": True},
              }[env_id]  # the widest variety of each env
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(1000):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert isinstance(r, float) and type(term) is bool and type(trunc) is bool
        total = 0.0
        for k, v in info.items():
            if k.startswith("reward_"):
                total += v
        assert r == total
        assert np.isfinite(obs).all() and env.observation_space.contains(obs)
        # the EMG proxy every step; the unassisted reference as the record it is computed from at the episode's end
        # (the default unassisted_emg="episode"), or as torques / activations where the env computes them anyway
        ref = info.get("tau_unassisted", info.get("unassisted_state"))
        assert "emg" in info and ref is not None and np.isfinite(ref).all()
        if "emg_unassisted" in info:
            assert set(info["emg"]) == set(info["emg_unassisted"])
        if term or trunc:
            obs, _ = env.reset()


@pytest.mark.parametrize("env_id", IDS)
def test_truncation_exactly_at_the_limit(env_id):
    env = gym.make(env_id)
    env.reset(seed=5)
    limit = ENVS[env_id][1]
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for k in range(1, limit + 1):
        _, _, term, trunc, _ = env.step(zero)
        assert not term
        assert trunc == (k == limit)


@pytest.mark.parametrize("env_id", IDS)
def test_nan_action_raises_and_nan_state_ends_the_episode(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    bad = np.zeros(env.action_space.shape, dtype=np.float32)
    bad[1] = np.nan
    with pytest.raises(ValueError, match=rf"{env_id}: action contains NaN"):
        env.step(bad)
    env.unwrapped.data.qvel[0] = np.nan
    obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert term and info["physics_diverged"] and np.isfinite(r) and np.isfinite(obs).all()


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_frames(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (48, 64, 3) and img.std() > 1
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_subproc_vec_env_spawn(env_id):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("srl_gym:" + env_id, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                        vec_env_kwargs={"start_method": "spawn"})
    obs = venv.reset()
    assert obs.shape[0] == 2
    _, rew, _, info = venv.step(np.zeros((2, *venv.action_space.shape), dtype=np.float32))
    assert rew.shape == (2,) and "emg" in info[0]
    venv.close()


@pytest.mark.parametrize("env_id", IDS)
def test_reseeding_repeats_bit_for_bit(env_id):
    """reset(5), reset(11), reset(5): the two seed-5 episodes are identical (every warm start, filter and counter is
    reset; Bracing's EMG warm start was not before the env layer)."""
    env = gym.make(env_id)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(40):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            out.append(np.concatenate([obs, [r], list(info["emg"].values())]))
            if term or trunc:
                break
        return out

    a, _, c = episode(5), episode(11), episode(5)
    assert len(a) == len(c) and all(np.array_equal(x, y) for x, y in zip(a, c))


EMG_IDS = [i for i in IDS if "HumanSRL" not in i]  # the HumanSRL views always ask for the per-step reference


@pytest.mark.parametrize("env_id", EMG_IDS)
def test_unassisted_reference_is_the_same_computed_at_the_end_or_every_step(env_id):
    """unassisted_emg="episode" (records, computed in episode_metrics), "torque" and "step" give one reference."""
    summaries = {}
    for mode in ("episode", "torque", "step"):
        env = gym.make(env_id, unassisted_emg=mode)
        env.reset(seed=3)
        env.action_space.seed(3)
        infos = []
        for _ in range(60):
            *_, term, trunc, info = env.step(env.action_space.sample())
            infos.append(info)
            if term or trunc:
                break
        assert ("unassisted_state" in infos[-1]) == (mode == "episode" and "emg_unassisted" not in infos[-1])
        summaries[mode] = env.unwrapped.episode_metrics(infos)
    ref = summaries["step"]["emg_unassisted_mean"]
    assert max(ref.values()) > 0.0
    for mode in ("episode", "torque"):
        got = summaries[mode]["emg_unassisted_mean"]
        assert got.keys() == ref.keys()
        np.testing.assert_allclose(list(got.values()), list(ref.values()), rtol=1e-6, atol=1e-9, err_msg=mode)


def test_each_watched_warning_and_a_nonfinite_state_count_as_divergence():
    """physics_diverged: each of MuJoCo's watched warnings (bad qpos, qvel, qacc, ctrl) counts, read through the
    live view of the counters as the step reads them or from the data; the counters are cleared; another warning
    (a full contact buffer) and a finite state do not count; a NaN velocity does."""
    import mujoco

    from srl_gym.envs.base import DIVERGENCE_WARNINGS, physics_diverged

    env = gym.make("srl_gym/Bracing-v0").unwrapped
    env.reset(seed=0)
    d, counts = env.physics.data, env.physics.warning_counts
    assert not physics_diverged(d, counts=counts)
    for w in DIVERGENCE_WARNINGS:
        for view in (counts, None):
            d.warning[w].number = 1
            assert physics_diverged(d, counts=view)
            assert d.warning[w].number == 0
    d.warning[mujoco.mjtWarning.mjWARN_CONTACTFULL].number = 1
    assert not physics_diverged(d, counts=counts)
    d.qvel[0] = np.nan
    assert physics_diverged(d, counts=counts)


def test_joint_groups_give_their_first_addresses_only_when_consecutive():
    """JointGroup.first_addresses: the (qpos, qvel) start of a consecutive run (what the compiled humans read), and a
    ValueError naming the joints and addresses otherwise."""
    import mujoco

    from srl_gym.envs.physics import JointGroup

    xml = """<mujoco><worldbody><body><joint name="a"/><geom size=".1" mass="1"/>
      <body><joint name="b"/><geom size=".1" mass="1"/><body><joint name="c"/><geom size=".1" mass="1"/>
      </body></body></body></worldbody><actuator><motor name="a_motor" joint="a"/><motor name="b_motor" joint="b"/>
      <motor name="c_motor" joint="c"/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    assert JointGroup(m, d, ("b", "c")).first_addresses() == (1, 1)
    with pytest.raises(ValueError, match=r"joints \['a', 'c'\] are not consecutive.*qpos \[0, 2\]"):
        JointGroup(m, d, ("a", "c")).first_addresses()
