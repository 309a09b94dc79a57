"""Joint training of both agents of `human_srl_v0` with independent PPO, alternating (``python -m srl_gym.train
--multiagent``).

    python -m srl_gym.train --multiagent --task sit_to_stand --total-timesteps 20000 --rounds 2 --out runs/ma_sts

Each round trains the SRL for ``total_timesteps / rounds`` steps against the current human, then the human for as
many steps against the current SRL (each agent through its single-agent view, the other agent's policy frozen
while it learns). In the first round the SRL's partner is a scripted human (``--human-start``, default
``healthy``): a random human policy would only flail. Each agent has its own PPO (no parameter sharing: the spaces
differ) without observation normalisation, so that each saved policy runs on raw observations as the other's
partner. The run folder holds ``srl.zip``, ``human.zip``, ``config.yaml`` and ``metrics.json`` (an evaluation of
the two learned policies together in the ParallelEnv). Same seed, same result on CPU.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import yaml

#: PPO settings of both agents (short episodes of a few hundred steps; small nets train fast on CPU).
PPO_KWARGS = {"n_steps": 512, "batch_size": 128, "n_epochs": 5, "learning_rate": 3.0e-4, "gamma": 0.99,
              "gae_lambda": 0.95, "clip_range": 0.2}
POLICY_KWARGS = {"net_arch": [64, 64], "log_std_init": -1.0}


def _reset_partner(policy, seed):
    from srl_gym.multiagent.single_agent import reset_partner

    reset_partner(policy, seed)


class _PolicyRef:
    """A partner whose policy can be swapped between rounds (``predict()`` of the current one)."""

    def __init__(self, policy):
        self.policy = policy

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.policy.predict(obs, state, episode_start, deterministic)

    def reset(self, seed=None):
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            _reset_partner(self.policy, seed)


def evaluate_pair(task: str, srl, human, episodes: int, seed: int, env_kwargs: dict | None = None) -> dict:
    """Both policies together in the ParallelEnv: mean return per agent, success rate (``is_success`` of the last
    step, as SB3's evaluation reads it), mean EMG proxy with the SRL and without it."""
    from srl_gym.multiagent.human_srl_v0 import parallel_env

    env = parallel_env(task=task, **(env_kwargs or {}))
    returns = {"human": [], "srl": []}
    successes, emg, emg_u = [], [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        ret = {"human": 0.0, "srl": 0.0}
        ok = False
        while env.agents:
            acts = {"human": human.predict(obs["human"], deterministic=True)[0],
                    "srl": srl.predict(obs["srl"], deterministic=True)[0]}
            obs, rew, _, _, info = env.step(acts)
            for a in rew:
                ret[a] += rew[a]
            i = info["srl"]
            if "emg" in i:
                emg.append(np.mean(list(i["emg"].values())))
                emg_u.append(np.mean(list(i["emg_unassisted"].values())))
            ok = bool(i.get("is_success", False))
        for a in ret:
            returns[a].append(ret[a])
        successes.append(ok)
    env.close()
    return {"episodes": episodes, "success_rate": float(np.mean(successes)),
            "return_human": float(np.mean(returns["human"])), "return_srl": float(np.mean(returns["srl"])),
            "emg_mean": float(np.mean(emg)) if emg else None, "emg_unassisted_mean": float(np.mean(emg_u)) if emg_u
            else None}


def train_joint(task: str, total_timesteps: int, rounds: int, seed: int, out: Path, human_start: str = "healthy",
                env_kwargs: dict | None = None, eval_episodes: int = 5) -> dict:
    """Alternating independent PPO of the SRL and the human (see the module docstring); returns the metrics."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.utils import set_random_seed

    from srl_gym.errors import ConfigError
    from srl_gym.multiagent.humans import HUMAN_POLICIES
    from srl_gym.multiagent.single_agent import HumanSRLSingleAgentEnv
    from srl_gym.multiagent.tasks import TASKS

    if task not in TASKS:
        raise ConfigError(f"--task {task!r} is not a multi-agent task (valid tasks: {', '.join(TASKS)})")
    if human_start not in HUMAN_POLICIES:
        raise ConfigError(f"--human-start {human_start!r} is not a scripted human ({', '.join(HUMAN_POLICIES)})")
    if rounds < 1 or total_timesteps < rounds:
        raise ConfigError(f"--rounds must be >= 1 and <= --total-timesteps, got {rounds} and {total_timesteps}")
    env_kwargs = dict(env_kwargs or {})
    torch.set_num_threads(1)
    set_random_seed(seed)
    out.mkdir(parents=True, exist_ok=True)
    config = {"task": task, "total_timesteps": total_timesteps, "rounds": rounds, "seed": seed,
              "human_start": human_start, "env_kwargs": env_kwargs, "ppo": PPO_KWARGS, "policy_kwargs": POLICY_KWARGS}
    (out / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))

    human_partner = _PolicyRef(None)
    srl_partner = _PolicyRef(None)
    srl_env = HumanSRLSingleAgentEnv(task=task, agent="srl", partner=human_partner, **env_kwargs)
    human_env = HumanSRLSingleAgentEnv(task=task, agent="human", partner=srl_partner, **env_kwargs)
    from srl_gym.multiagent.humans import make_human_policy

    human_partner.policy = make_human_policy(human_start, srl_env)
    srl_env.reset(seed=seed)
    human_env.reset(seed=seed + 1)
    srl_model = PPO("MlpPolicy", Monitor(srl_env), seed=seed, device="cpu", verbose=0, policy_kwargs=POLICY_KWARGS,
                    **PPO_KWARGS)
    human_model = PPO("MlpPolicy", Monitor(human_env), seed=seed + 1, device="cpu", verbose=0,
                      policy_kwargs=POLICY_KWARGS, **PPO_KWARGS)
    srl_partner.policy = srl_model
    per_round = total_timesteps // rounds
    t0 = time.perf_counter()
    history = []
    for r in range(rounds):
        srl_model.learn(per_round, reset_num_timesteps=r == 0)  # round 1: against the scripted human
        human_model.learn(per_round, reset_num_timesteps=r == 0)  # against the SRL just trained
        human_partner.policy = human_model  # the SRL's partner from round 2 on
        history.append({"round": r + 1, **evaluate_pair(task, srl_model, human_model, 1, seed + 10_000, env_kwargs)})
    wall = time.perf_counter() - t0
    srl_model.save(out / "srl.zip")
    human_model.save(out / "human.zip")
    metrics = {"task": task, "train_wall_time_s": wall, "train_steps_per_agent": per_round * rounds,
               "rounds": history,
               "final": evaluate_pair(task, PPO.load(out / "srl.zip", device="cpu"),
                                      PPO.load(out / "human.zip", device="cpu"), eval_episodes, seed + 20_000,
                                      env_kwargs)}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    srl_env.close()
    human_env.close()
    return metrics
