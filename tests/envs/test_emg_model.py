"""``emg_model="musculoskeletal"`` in the envs whose joints MyoLeg / MyoArm cover (issue 18 items 1-2): the papers'
muscles by name, the reserve reported, the same reference whether computed per step or at the episode's end, and the
scripted controllers still lowering the papers' muscles against the unassisted reference."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym.policy import scripted_controller

COVERED = {"srl_gym/SitToStand-v0": ("vastus_lateralis_r", "vastus_lateralis_l"),
           "srl_gym/GaitFollow-v0": ("soleus_l", "medial_gastrocnemius_l"),
           "srl_gym/WELiBotAssist-v0": ("biceps_brachii_r",)}


def scripted_episode(env_id, steps, **kwargs):
    env = gym.make(env_id, emg_model="musculoskeletal", **kwargs)
    obs, _ = env.reset(seed=0)
    policy = scripted_controller(env)
    if hasattr(policy, "reset"):
        policy.reset()
    infos = []
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(policy.predict(obs, deterministic=True)[0])
        infos.append(info)
        if term or trunc:
            break
    return env, infos


@pytest.mark.parametrize("env_id, muscles", list(COVERED.items()))
def test_scripted_controller_lowers_the_papers_muscles_with_the_musculoskeletal_model(env_id, muscles):
    steps = {"srl_gym/SitToStand-v0": 350, "srl_gym/GaitFollow-v0": 300, "srl_gym/WELiBotAssist-v0": 250}[env_id]
    env, infos = scripted_episode(env_id, steps)
    info = infos[-1]
    assert set(muscles) <= set(info["emg"]) and set(info["emg_reserve"]) == set(env.unwrapped.emg.joints)
    assert all(np.isfinite(v) and v >= 0 for v in info["emg_reserve"].values())
    change = env.unwrapped.episode_metrics(infos)["emg_change_pct"]
    for m in muscles:
        assert change[m] is not None and change[m] < -3.0, (m, change[m])


def test_end_of_episode_reference_equals_the_per_step_one():
    out = {}
    for mode in ("episode", "step"):
        env, infos = scripted_episode("srl_gym/SitToStand-v0", 120, unassisted_emg=mode)
        out[mode] = env.unwrapped.episode_metrics(infos)["emg_unassisted_mean"]
    np.testing.assert_allclose(list(out["episode"].values()), list(out["step"].values()), rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("env_id", ["srl_gym/GraspReach-v0", "srl_gym/Bracing-v0"])
def test_uncovered_envs_refuse_the_musculoskeletal_model_by_name(env_id):
    with pytest.raises(ValueError, match="not available for this env.*torque_share"):
        gym.make(env_id, emg_model="musculoskeletal")


def test_unknown_emg_model_is_refused():
    with pytest.raises(ValueError, match=r"emg_model must be one of \['torque_share', 'musculoskeletal'\]"):
        gym.make("srl_gym/SitToStand-v0", emg_model="opensim")
