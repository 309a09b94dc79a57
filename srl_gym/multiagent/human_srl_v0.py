"""``human_srl_v0``: the human and the SRL as two PettingZoo agents (Huo §IV-E: human-dominant, robot-dominant and
shared control become choices of the two policies).

    from srl_gym.multiagent import human_srl_v0
    env = human_srl_v0.parallel_env(task="sit_to_stand")   # ParallelEnv, agents "human" and "srl"
    aec = human_srl_v0.env(task="handover")                 # AEC, via PettingZoo's parallel_to_aec

Tasks (`srl_gym.multiagent.tasks.TASKS`): ``"sit_to_stand"`` (SitToStand-v0's physics) and ``"handover"``
(`srl_gym.envs.handover.HandoverEnv`). The env drives one instance of the single-agent env class (``env.core``)
with the human's torque taken from the human agent instead of the built-in controller: same physics, model builder
and metrics.

## Agents
``"srl"``: the single-agent env's observation and action (normalised motor torques, see its docstring).
``"human"``: joint torques as fractions of its strength (see `srl_gym.multiagent.tasks` per task).

## Rewards (every term in the agent's ``info`` as ``reward_*``; the reward is their sum)
human: ``reward_effort`` = -w_effort x mean EMG proxy; ``reward_progress`` = w_progress x task progress (0..1);
``reward_success`` = w_success x is_success.
srl: ``reward_assist`` = w_assist x (mean EMG proxy without the SRL - with it), the reduction of the human's
effort; ``reward_task`` = the single-agent env's own reward (its terms in ``info["task_terms"]``; it includes the
success bonus). ``shared_reward=True`` gives both agents the sum of all five terms.

## Episode end
Both agents end together: termination when the core env terminates (object dropped, physics diverged),
truncation after ``max_cycles`` steps (350 for sit_to_stand, 1000 for gait, 500 for handover). On divergence
both get -10 (``reward_diverged``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from srl_gym.envs.base import DIVERGENCE_REWARD, checked_action
from srl_gym.multiagent.tasks import TASKS, make_task

AGENTS = ("human", "srl")


class HumanSRLParallelEnv(ParallelEnv):
    """Two-agent view of a single-agent srl-gym env; see the module docstring."""

    metadata = {"name": "human_srl_v0", "render_modes": ["rgb_array", "depth_array"], "is_parallelizable": True,
                "render_fps": 50}

    def __init__(self, task: str = "sit_to_stand", shared_reward: bool = False, effort_weight: float = 1.0,
                 progress_weight: float = 1.0, success_weight: float = 1.0, assist_weight: float = 1.0,
                 max_cycles: int | None = None, render_mode: str | None = None, **kwargs):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"human_srl_v0: render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        weights = {"effort_weight": effort_weight, "progress_weight": progress_weight,
                   "success_weight": success_weight, "assist_weight": assist_weight}
        for k, v in weights.items():
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"human_srl_v0: {k} must be a finite number >= 0, got {v!r}")
        if max_cycles is not None and int(max_cycles) < 1:
            raise ValueError(f"human_srl_v0: max_cycles must be >= 1, got {max_cycles!r}")
        if render_mode is not None:
            kwargs["render_mode"] = render_mode
        self.task = make_task(task, **kwargs)
        self.task_name = task
        self.core = self.task.core
        self.render_mode = render_mode
        self.shared_reward = bool(shared_reward)
        self.w = {k.removesuffix("_weight"): float(v) for k, v in weights.items()}
        self.max_cycles = int(max_cycles) if max_cycles is not None else self.task.max_cycles
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.observation_spaces = {"human": self.task.human_observation_space, "srl": self.core.observation_space}
        self.action_spaces = {"human": self.task.human_action_space, "srl": self.core.action_space}
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.core.dt))}
        self.env_id = f"human_srl_v0[{task}]"
        self.num_steps = 0
        self._srl_obs = None

    # ------------------------------------------------------------------------------ spaces
    def observation_space(self, agent: str):
        return self.observation_spaces[self._agent(agent)]

    def action_space(self, agent: str):
        return self.action_spaces[self._agent(agent)]

    def _agent(self, agent: str) -> str:
        if agent not in AGENTS:
            raise ValueError(f"{self.env_id}: unknown agent {agent!r} (agents: {list(AGENTS)})")
        return agent

    @property
    def dt(self) -> float:
        return self.core.dt

    # ------------------------------------------------------------------------------ API
    def reset(self, seed: int | None = None, options: dict | None = None):
        # PettingZoo's API test passes arbitrary options: only the keys the core env knows go on (the core env
        # refuses unknown keys when used directly)
        known = getattr(self.core, "RESET_OPTIONS", ())
        options = {k: v for k, v in (options or {}).items() if k in known}
        srl_obs, core_info = self.core.reset(seed=seed, options=options)
        self.agents = list(AGENTS)
        self.num_steps = 0
        self._srl_obs = srl_obs
        obs = {"human": self.task.human_obs(), "srl": srl_obs}
        return obs, {a: dict(core_info) for a in self.agents}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError(f"{self.env_id}: step() after the episode ended; call reset()")
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self.agents]
        if missing or extra:
            raise ValueError(f"{self.env_id}: actions must have one entry per live agent {self.agents}; "
                             f"missing {missing}, unexpected {extra}")
        a_h = checked_action(f"{self.env_id} human", self.action_spaces["human"], actions["human"])
        a_s = checked_action(f"{self.env_id} srl", self.action_spaces["srl"], actions["srl"])
        srl_obs, task_reward, term, _, info = self.core.step(a_s, **self.task.step_kwargs(a_h))
        self.num_steps += 1
        trunc = self.num_steps >= self.max_cycles
        human_obs = self.task.human_obs()
        if info.get("physics_diverged"):
            srl_obs = np.nan_to_num(srl_obs, nan=0.0, posinf=0.0, neginf=0.0)
            human_obs = np.nan_to_num(human_obs, nan=0.0, posinf=0.0, neginf=0.0)
            terms = {"human": {"reward_diverged": DIVERGENCE_REWARD}, "srl": {"reward_diverged": DIVERGENCE_REWARD}}
            base = {"physics_diverged": True}
        else:
            terms = self._reward_terms(info, task_reward)
            base, task_terms = {}, {}
            for k, v in info.items():  # one pass: the core env's reward terms go under "task_terms"
                if k.startswith("reward_"):
                    task_terms[k] = v
                else:
                    base[k] = v
            base["task_terms"] = task_terms
        if self.shared_reward and not info.get("physics_diverged"):
            union = {**terms["human"], **terms["srl"]}
            terms = {"human": union, "srl": dict(union)}
        rewards, infos = {}, {}
        for agent in AGENTS:
            total = 0.0
            for v in terms[agent].values():
                total += v
            rewards[agent] = float(total)
            infos[agent] = {**base, **terms[agent]}
        obs = {"human": human_obs, "srl": srl_obs}
        self._srl_obs = srl_obs
        terminations = dict.fromkeys(AGENTS, bool(term))
        truncations = dict.fromkeys(AGENTS, bool(trunc and not term))
        if term or trunc:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _reward_terms(self, info: dict, task_reward: float) -> dict[str, dict[str, float]]:
        emg, emg_u = self.task.effort(info)
        w = self.w
        human = {"reward_effort": -w["effort"] * emg,
                 "reward_progress": w["progress"] * self.task.progress(info),
                 "reward_success": w["success"] * float(self.task.success(info))}
        srl = {"reward_assist": w["assist"] * (emg_u - emg), "reward_task": float(task_reward)}
        return {"human": human, "srl": srl}

    def render(self):
        return self.core.render()

    def close(self):
        self.core.close()

    def scripted_srl(self):
        """The suite's scripted SRL controller for this task (`agents.scripted`), with SB3's ``predict()``."""
        return self.task.scripted_srl()


def parallel_env(task: str = "sit_to_stand", **kwargs) -> HumanSRLParallelEnv:
    """The ParallelEnv of ``task`` (one of ``srl_gym.multiagent.tasks.TASKS``); kwargs as `HumanSRLParallelEnv`
    and the task's single-agent env."""
    return HumanSRLParallelEnv(task=task, **kwargs)


def env(task: str = "sit_to_stand", **kwargs):
    """The AEC version (PettingZoo's ``parallel_to_aec``): the human acts first, then the SRL, each step."""
    return parallel_to_aec(parallel_env(task=task, **kwargs))


raw_env = parallel_env
__all__ = ["AGENTS", "TASKS", "HumanSRLParallelEnv", "env", "parallel_env", "raw_env"]
