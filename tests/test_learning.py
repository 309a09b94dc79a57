"""Learned controllers (issue #15): residual learning over the scripted controllers, behaviour cloning, pretrained
agents stored without pickle."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym import pretrained
from srl_gym.errors import ConfigError
from srl_gym.policy import scripted_controller
from srl_gym.wrappers import Residual


@pytest.mark.parametrize("env_id", ["srl_gym/GraspReach-v0", "srl_gym/SitToStand-v0", "srl_gym/WELiBotAssist-v0"])
def test_residual_with_a_zero_policy_is_the_scripted_episode(env_id):
    env = gym.make(env_id)
    ctrl = scripted_controller(env)
    obs, _ = env.reset(seed=7)
    ctrl.reset()
    ref_obs, ref_r = [obs], []
    for _ in range(60):
        obs, r, *_ = env.step(ctrl.predict(obs)[0])
        ref_obs.append(obs)
        ref_r.append(r)
    res = gym.make("srl_gym/Residual-v0", env_id=env_id, scale=0.3)
    n = env.observation_space.shape[0]
    obs, _ = res.reset(seed=7)
    got_obs, got_r = [obs[:n]], []
    for _ in range(60):
        obs, r, *_ = res.step(np.zeros(res.action_space.shape, np.float32))
        got_obs.append(obs[:n])
        got_r.append(r)
    np.testing.assert_array_equal(np.array(got_obs), np.array(ref_obs))
    assert got_r == ref_r
    assert res.observation_space.shape == (n + env.action_space.shape[0],)  # the scripted action is observed


def test_residual_adds_the_scaled_correction_and_rejects_bad_scales():
    res = Residual(gym.make("srl_gym/SitToStand-v0"), scale=0.5)
    obs, _ = res.reset(seed=0)
    base = obs[-3:].copy()
    _, _, _, _, info = res.step(np.array([1.0, -0.4, 0.2], np.float32))
    np.testing.assert_allclose(info["action_applied"], np.clip(base + 0.5 * np.array([1.0, -0.4, 0.2]), -1, 1),
                               rtol=1e-6)
    for bad in (0.0, -1.0, 3.0, float("nan")):
        with pytest.raises(ConfigError, match="scale must be in"):
            Residual(gym.make("srl_gym/SitToStand-v0"), scale=bad)


def test_behaviour_cloning_lowers_the_imitation_loss_on_held_out_demonstrations():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from srl_gym.imitation import behaviour_clone, collect_demonstrations

    env = gym.make("srl_gym/SitToStand-v0")
    demos = collect_demonstrations(env, scripted_controller(env), 6, 2_000_000)
    assert demos.episode_success.all() and demos.dones.sum() == 6
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("srl_gym/SitToStand-v0")]))
    model = PPO("MlpPolicy", venv, policy_kwargs={"net_arch": [64, 64]}, seed=0, device="cpu")
    r = behaviour_clone(model, demos, venv, epochs=60, held_out=0.34, seed=0)
    assert r["held_out_steps"] == 2 * 350  # two whole episodes held out
    assert r["nll_after"]["held_out"] < r["nll_before"]["held_out"] - 0.5
    assert r["value_mse_after"]["held_out"] < r["value_mse_before"]["held_out"]
    np.testing.assert_allclose(venv.obs_rms.mean, demos.obs.mean(axis=0), rtol=1e-6, atol=1e-3)  # stats from demos


def test_shipped_agents_load_without_unpickling(monkeypatch, tmp_path):
    agents = pretrained.available()
    assert agents, "no pretrained agent is shipped"
    # the libraries' own import-time machinery (torch._dynamo) is not the agent's loading: import it first
    import stable_baselines3.common.policies  # noqa: F401
    import torch  # noqa: F401

    pretrained.PretrainedAgent(next(iter(agents)))

    def refuse(*a, **k):
        raise AssertionError("pickle used while loading a pretrained agent")

    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(pickle, "Unpickler", refuse)
    for name, m in agents.items():
        env = gym.make(m["train_env_id"] if not m.get("design_conditioned") else m["env_id"],
                       **({} if m.get("design_conditioned") else m.get("env_kwargs") or {}))
        if m.get("design_conditioned"):
            env = gym.make("srl_gym/DesignConditioned-v0", **m["env_kwargs"])
        agent = pretrained.load_agent(env, name)
        obs, _ = env.reset(seed=0)
        a, _ = agent.predict(obs)
        assert env.action_space.contains(a.astype(env.action_space.dtype))
    # a weights file with an object array (what a crafted pickle payload needs) is refused
    bad = tmp_path / "evil"
    bad.mkdir()
    np.savez(bad / "policy.npz", x=np.array([object()], dtype=object))
    (bad / "manifest.json").write_text('{"obs_dim": 1, "act_dim": 1}')
    monkeypatch.setattr(pretrained, "ROOT", tmp_path)
    with pytest.raises(ValueError, match="allow_pickle"):
        pretrained.PretrainedAgent("evil")


SHIPPED = sorted(pretrained.available())


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_agent_runs_and_the_return_ranks_it_as_the_task_score(name):
    """Each shipped agent's quick evaluation (2 seeded episodes, as ``evaluate --controller pretrained``), beside
    the task's scripted controller on the same episodes (design-conditioned agents: on the same random designs):
    where their task scores differ by more than 5 %, the env's return orders them the same way (issue #15: the
    reward must rank policies as the task's score does)."""
    from srl_gym.pretrained.__main__ import agent_and_scripted_reports
    from srl_gym.rollout import TASK_SCORES, task_score

    m = pretrained.available()[name]
    rep, ref = agent_and_scripted_reports(name, m, 2)
    assert np.isfinite(rep["return_mean"]) and rep["episodes"] == 2
    s, s_ref = task_score(m["env_id"], rep), task_score(m["env_id"], ref)
    assert s is not None and s_ref is not None, (name, m["env_id"])
    if abs(s - s_ref) > 0.05 * max(abs(s), abs(s_ref), 1e-9):
        learned_better = (s > s_ref) == TASK_SCORES[m["env_id"]][1]
        assert (rep["return_mean"] > ref["return_mean"]) == learned_better, (name, s, s_ref, rep["return_mean"],
                                                                            ref["return_mean"])


def test_pretrained_cli_lists_every_agent_and_refuses_unknown_names(capsys):
    from srl_gym.pretrained.__main__ import main

    assert main(["list", "--markdown"]) == 0
    out = capsys.readouterr().out
    for name in SHIPPED:
        assert f"| `{name}` |" in out
    assert main(["score", "no_such_agent"]) == 2
    err = capsys.readouterr().err
    assert "no_such_agent" in err and SHIPPED[0] in err


def test_pretrained_agent_refuses_an_env_in_another_action_mode():
    """The shipped agents act in their training env's action mode; an env in another mode would misread every
    action, so loading refuses it and names the mode to use."""
    from srl_gym.pretrained import load_agent

    with pytest.raises(ConfigError, match="action_mode='torque'"):
        load_agent(gym.make("srl_gym/SitToStand-v0", action_mode="joint_pd"))
    assert load_agent(gym.make("srl_gym/SitToStand-v0")).name == "sit_to_stand"


def test_every_recipe_resolves_and_its_shipped_agent_was_built_by_it(tmp_path):
    """Each recipe of configs/train/pretrained.yaml is a valid training run (its config file, e.g. ppo_tuned.yaml,
    loads for its env), and the agent shipped under its name was trained by it: a recipe changed without rebuilding
    its agent fails here."""
    from srl_gym.pretrained.__main__ import load_recipes, train_args
    from srl_gym.train import build_config, build_parser

    shipped = pretrained.available()
    recipes = load_recipes()
    assert set(shipped) <= set(recipes)
    for name, r in recipes.items():
        cfg = build_config(build_parser().parse_args(train_args(r, tmp_path / name)))
        assert cfg.env == r["env"] and cfg.n_timesteps == r["n_timesteps"]
        if name not in shipped:
            continue
        m = shipped[name]
        assert m["train_env_id"] == r["env"], name
        assert m["n_timesteps"] == r["n_timesteps"], name
        assert m.get("residual") == cfg.residual, name
        assert bool(m.get("pretrain")) == bool(r.get("pretrain")), name
        assert m["policy_kwargs"] == cfg.policy_kwargs, name
