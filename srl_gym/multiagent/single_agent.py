"""Single-agent views of `human_srl_v0`: one agent exposed as a Gymnasium env, the other driven by a fixed policy.

``srl_gym/HumanSRL-SitToStand-v0`` and ``srl_gym/HumanSRL-Handover-v0`` expose the SRL with a scripted human from
`srl_gym.multiagent.humans` (``human_policy="healthy"`` by default; any name of ``HUMAN_POLICIES`` there, with
``human_policy_kwargs``), so SB3 trains the SRL directly. ``human`` is, as in every srl-gym env, the human's body
(config name, e.g. ``"hemiparetic_right"``) and goes to the single-agent env with the other keyword arguments.
The two agents' spaces differ, which SuperSuit's ``pettingzoo_env_to_vec_env_v1`` does not allow; this view needs
no SuperSuit.

``agent="human"`` exposes the human instead, its partner being the task's scripted SRL (``partner="scripted"``) or
any object with SB3's ``predict()`` (a trained PPO model): `srl_gym.train --multiagent` alternates the two.
Observation, action, reward, termination, truncation and info are the exposed agent's entries of the ParallelEnv's.
"""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np

from srl_gym.envs.base import checked_action
from srl_gym.multiagent.human_srl_v0 import AGENTS, HumanSRLParallelEnv


def reset_partner(policy, seed: int) -> None:
    """Start a partner's episode: ``reset(seed=...)`` if its reset takes a seed (scripted humans), ``reset()`` if
    it takes none (scripted SRLs), nothing if it has no reset (SB3 models)."""
    reset = getattr(policy, "reset", None)
    if not callable(reset):
        return
    if "seed" in inspect.signature(reset).parameters:
        reset(seed=seed)
    else:
        reset()


class HumanSRLSingleAgentEnv(gym.Env):
    """One agent of `HumanSRLParallelEnv` (``task``) as a Gymnasium env; see the module docstring.

    ``partner``: for ``agent="srl"``, a scripted human name or a ``predict()`` policy (default ``human_policy``'s
    value, ``"healthy"``); for ``agent="human"``, ``"scripted"`` (the task's scripted SRL) or a ``predict()`` policy.
    Other keyword arguments go to `HumanSRLParallelEnv` and the task's single-agent env.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 50}
    task: str = "sit_to_stand"
    env_id: str = "srl_gym/HumanSRL"

    def __init__(self, human_policy="healthy", human_policy_kwargs: dict | None = None, agent: str = "srl",
                 partner=None, task: str | None = None, **kwargs):
        if agent not in AGENTS:
            raise ValueError(f"{self.env_id}: agent must be one of {list(AGENTS)}, got {agent!r}")
        if task is not None and type(self) is not HumanSRLSingleAgentEnv and task != self.task:
            raise ValueError(f"{self.env_id}: is the {self.task!r} task; got task={task!r} (use its own id)")
        self.task = task or self.task
        self.parallel = HumanSRLParallelEnv(task=self.task, **kwargs)
        self.agent, self.other = agent, "human" if agent == "srl" else "srl"
        if partner is None:
            partner = human_policy if agent == "srl" else "scripted"
        self.partner = self._make_partner(partner, human_policy_kwargs or {})
        self.observation_space = self.parallel.observation_space(agent)
        self.action_space = self.parallel.action_space(agent)
        self.render_mode = self.parallel.render_mode
        self.metadata = {**self.metadata, "render_fps": self.parallel.metadata["render_fps"]}
        self._partner_obs = None

    def _make_partner(self, partner, policy_kwargs: dict):
        if isinstance(partner, str):
            if self.other == "human":
                from srl_gym.multiagent.humans import make_human_policy

                return make_human_policy(partner, self.parallel, **policy_kwargs)
            if partner != "scripted":
                raise ValueError(f"{self.env_id}: the SRL partner must be 'scripted' or a policy with predict(), "
                                 f"got {partner!r}")
            return self.parallel.scripted_srl()
        if not callable(getattr(partner, "predict", None)):
            raise TypeError(f"{self.env_id}: partner must be a name or have SB3's predict(), got {type(partner)}")
        return partner

    # ------------------------------------------------------------------------------ access
    @property
    def core(self):
        """The single-agent env whose physics this is."""
        return self.parallel.core

    @property
    def data(self):
        return self.parallel.core.data

    @property
    def model(self):
        return self.parallel.core.model

    @property
    def design(self):
        return self.parallel.core.design

    @property
    def dt(self) -> float:
        return self.parallel.dt

    # ------------------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, infos = self.parallel.reset(seed=seed, options=options)
        reset_partner(self.partner, int(self.np_random.integers(2**31 - 1)))
        self._partner_obs = obs[self.other]
        return obs[self.agent], infos[self.agent]

    def step(self, action):
        a = checked_action(self.env_id, self.action_space, action)
        other, _ = self.partner.predict(self._partner_obs, deterministic=True)
        other = np.asarray(other, dtype=np.float64)
        if not np.isfinite(other).all():
            d = self.data
            if np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all():
                raise ValueError(f"{self.env_id}: the {self.other} partner returned a non-finite action "
                                 f"{other.tolist()} from a finite state")
            other = np.zeros_like(other)  # a diverged state: the env ends the episode as physics_diverged
        obs, rew, term, trunc, info = self.parallel.step({self.agent: a, self.other: other})
        self._partner_obs = obs[self.other]
        ag = self.agent
        return obs[ag], rew[ag], term[ag], trunc[ag], info[ag]

    def episode_metrics(self, infos: list[dict]) -> dict:
        """The core env's end-of-episode metrics of this agent's infos (which carry the core env's entries)."""
        return self.core.episode_metrics(infos)

    def render(self):
        return self.parallel.render()

    def close(self):
        self.parallel.close()


class HumanSRLSitToStandEnv(HumanSRLSingleAgentEnv):
    """``srl_gym/HumanSRL-SitToStand-v0``: the SRL of SitToStand-v0 with a scripted human agent."""

    task = "sit_to_stand"
    env_id = "srl_gym/HumanSRL-SitToStand-v0"


class HumanSRLGaitEnv(HumanSRLSingleAgentEnv):
    """``srl_gym/HumanSRL-Gait-v0``: the SRL of GaitFollow-v0 with a scripted human agent."""

    task = "gait"
    env_id = "srl_gym/HumanSRL-Gait-v0"


class HumanSRLHandoverEnv(HumanSRLSingleAgentEnv):
    """``srl_gym/HumanSRL-Handover-v0``: the SRL hands objects to a scripted human agent."""

    task = "handover"
    env_id = "srl_gym/HumanSRL-Handover-v0"
