"""Policies with SB3's ``predict()`` signature (``PolicyPredictor``) and the scripted controller of each env id.

``ScriptedPolicy`` is the base of every scripted controller (`agents.scripted`) and scripted human
(`srl_gym.multiagent.humans`): ``predict(obs) -> (action, state)`` for one env, so
``stable_baselines3.common.evaluation.evaluate_policy`` and `srl_gym.evaluate` treat them like learned policies.

The scripted controllers live in the ``agents`` package, which builds on ``srl_gym``; ``srl_gym`` does not import
it. ``srl_gym.registration.SCRIPTED`` names each id's controller as a ``"module:Class"`` entry point (as Gymnasium
names env classes), resolved when a controller is asked for (:func:`scripted_controller`).
"""

from __future__ import annotations

import importlib

import mujoco
import numpy as np

from srl_gym.errors import ConfigError


class ScriptedPolicy:
    """Base: ``predict(obs) -> (action, state)`` for a single env (batched obs of one row accepted)."""

    def __init__(self, env):
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env

    def reset(self) -> None:
        """Called at episode start (``episode_start`` of predict)."""

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation)
        batched = obs.ndim == 2
        if batched and obs.shape[0] != 1:
            raise ValueError(f"{type(self).__name__} drives one env; got a batch of {obs.shape[0]} observations")
        if episode_start is not None and np.any(episode_start):
            self.reset()
        action = self._act(obs[0] if batched else obs)
        return (action[None] if batched else action), state

    def _act(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError


def joint_inertia(model, data, dofs: np.ndarray) -> np.ndarray:
    """Diagonal of the joint-space inertia matrix at ``dofs`` (for inertia-scaled PD gains)."""
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return np.diag(full)[dofs]


def joint_inertia_block(model, data, dofs: np.ndarray) -> np.ndarray:
    """The block of the joint-space inertia matrix at ``dofs`` (rows and columns; for computed-torque gains on
    coupled joints)."""
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return full[np.ix_(dofs, dofs)]


def require_action_mode(policy: ScriptedPolicy, modes: tuple[str, ...]) -> None:
    """ValueError naming the controller, the env's ``action_mode`` and the modes the controller supports."""
    mode = getattr(policy.env, "action_mode", "torque")
    if mode not in modes:
        raise ValueError(f"{type(policy).__name__} commands action_mode {list(modes)}; the env uses {mode!r} "
                         f"(make it with action_mode={modes[0]!r})")


def load_entry_point(entry: str):
    """The object an ``"module:attr"`` entry point names."""
    mod, _, attr = entry.partition(":")
    return getattr(importlib.import_module(mod), attr)


def env_id_of(env) -> str:
    spec = getattr(env, "spec", None) or getattr(getattr(env, "unwrapped", env), "spec", None)
    return spec.id if spec is not None else getattr(getattr(env, "unwrapped", env), "env_id", "")


class TaskFollowingController:
    """The scripted controller of the task env inside a wrapper (`DesignConditioned`, `Residual`), rebuilt whenever
    the wrapper installs a new task env (a new design of an env without ``set_design``); observations are cut to the
    task env's own (a design-conditioned observation appends the design)."""

    def __init__(self, wrapper, **kwargs):
        self.wrapper, self.kwargs = wrapper, kwargs
        self._ctrl, self._for = None, None

    def _current(self):
        task = self.wrapper.task_env
        if self._ctrl is None or self._for is not task:
            self._ctrl, self._for = scripted_controller(self.wrapper.env, **self.kwargs), task
        return self._ctrl

    def reset(self) -> None:
        self._current().reset()

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        ctrl = self._current()
        n = self._for.observation_space.shape[0]
        obs = np.asarray(observation)
        return ctrl.predict(obs[..., :n], state, episode_start, deterministic)


def scripted_controller(env, **kwargs) -> ScriptedPolicy:
    """The scripted controller of ``env``'s id (``srl_gym.registration.SCRIPTED``), built on ``env``; a HumanSRL-*
    view gets its task's scripted SRL; a `DesignConditioned` env its task's (`TaskFollowingController`). ConfigError
    for an id without one."""
    from srl_gym.registration import SCRIPTED
    from srl_gym.wrappers import DesignConditioned

    base = env.unwrapped if hasattr(env, "unwrapped") else env
    if isinstance(base, DesignConditioned):
        return TaskFollowingController(base, **kwargs)
    if hasattr(base, "parallel") and getattr(base, "agent", None) == "srl":
        return base.parallel.scripted_srl()
    env_id = env_id_of(env)
    if env_id not in SCRIPTED:
        raise ConfigError(f"no scripted controller for {env_id!r} (available: {', '.join(SCRIPTED)})")
    return load_entry_point(SCRIPTED[env_id])(env, **kwargs)
