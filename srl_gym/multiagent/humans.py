"""Scripted policies for the human agent of `srl_gym.multiagent.human_srl_v0`, with SB3's ``predict()`` signature.

All of them are the core env's own built-in human controller (computed-torque PD tracking of the task's reference
motion, `srl_gym.multiagent.tasks.TaskAdapter.tracking_action`), changed in one way each:

| name | policy | what changes |
|---|---|---|
| ``healthy`` | :class:`TrackingHuman` | nothing: reference tracking at full strength |
| ``weak`` | :class:`WeakHuman` | one side (default right) keeps ``strength`` (0.4) of its torque capacity |
| ``delayed`` | :class:`DelayedHuman` | tracks the reference ``lag_s`` (0.15 s) late: its intention lags the task |
| ``noisy`` | :class:`NoisyHuman` | tracks a reference perturbed by Ornstein-Uhlenbeck noise (``noise_deg`` 3 deg std,
  0.2 s correlation time): an uncertain intention |
| ``lazy`` | :class:`LazyHuman` | never exceeds ``effort`` (0.3) of its strength at any joint (a voluntary
  submaximal effort) and so leaves the rest to the SRL |

They are part of the HumanSRL-* envs' definition (the scripted partner of the SRL agent), so they live in
``srl_gym``; ``agents.human`` re-exports them. They are privileged like `agents.scripted`: built around one env
(the ParallelEnv, or the single-agent view, whose
``parallel`` attribute is used), they read its state. The noisy human draws from its own generator, seeded by
``reset(seed)`` (the single-agent view seeds it from its own ``np_random``), so the same seed gives the same run.
"""

from __future__ import annotations

import numpy as np

from srl_gym.fastmath import clip
from srl_gym.policy import ScriptedPolicy


def _parallel(env):
    env = env.unwrapped if hasattr(env, "unwrapped") else env
    return getattr(env, "parallel", env)


class TrackingHuman(ScriptedPolicy):
    """Reference tracking; the general form of every policy here (see the module table)."""

    def __init__(self, env, strength: float = 1.0, side: str = "right", lag_s: float = 0.0, noise_deg: float = 0.0,
                 noise_tau_s: float = 0.2, effort: float = 1.0, seed: int | None = None):
        self.env = _parallel(env)
        name = type(self).__name__
        if not (np.isfinite(strength) and 0.0 < strength <= 1.0):
            raise ValueError(f"{name}: strength must be in (0, 1], got {strength!r}")
        if side not in ("right", "left"):
            raise ValueError(f"{name}: side must be 'right' or 'left', got {side!r}")
        if not (np.isfinite(lag_s) and 0.0 <= lag_s <= 1.0):
            raise ValueError(f"{name}: lag_s must be in [0, 1] s, got {lag_s!r}")
        if not (np.isfinite(noise_deg) and 0.0 <= noise_deg <= 30.0):
            raise ValueError(f"{name}: noise_deg must be in [0, 30] deg, got {noise_deg!r}")
        if not (np.isfinite(noise_tau_s) and noise_tau_s > 0.0):
            raise ValueError(f"{name}: noise_tau_s must be > 0 s, got {noise_tau_s!r}")
        if not (np.isfinite(effort) and 0.0 <= effort <= 1.0):
            raise ValueError(f"{name}: effort must be in [0, 1], got {effort!r}")
        self.strength, self.side, self.lag_s = float(strength), side, float(lag_s)
        self.noise, self.noise_tau, self.effort = np.deg2rad(noise_deg), float(noise_tau_s), float(effort)
        self.rng = np.random.default_rng(seed)
        self._offset = None

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._offset = None

    def _ref_offset(self) -> np.ndarray | None:
        if self.noise == 0.0:
            return None
        task = self.env.task
        if self._offset is None:
            self._offset = self.rng.normal(0.0, self.noise, task.n_ref)
        else:  # exact discretisation of an Ornstein-Uhlenbeck process with stationary std ``noise``
            rho = np.exp(-self.env.dt / self.noise_tau)
            self._offset = rho * self._offset + np.sqrt(1.0 - rho**2) * self.rng.normal(0.0, self.noise, task.n_ref)
        return self._offset

    def _act(self, obs: np.ndarray) -> np.ndarray:
        task = self.env.task
        a = task.tracking_action(self.lag_s, self._ref_offset())
        if self.effort < 1.0:  # the joint torques; a grip command (handover) stays as it is
            a[: task.n_ref] = clip(a[: task.n_ref], -self.effort, self.effort)
        if self.strength < 1.0:
            cap = task.side_scale(self.side, self.strength)
            a = clip(a, -cap, cap)
        return a.astype(np.float32)


class WeakHuman(TrackingHuman):
    """An impaired side (hemiparesis): that side keeps ``strength`` of its torque capacity."""

    def __init__(self, env, strength: float = 0.4, side: str = "right", **kwargs):
        super().__init__(env, strength=strength, side=side, **kwargs)


class DelayedHuman(TrackingHuman):
    """Tracks the reference ``lag_s`` s late (intention uncertainty: the human follows the task late)."""

    def __init__(self, env, lag_s: float = 0.15, **kwargs):
        super().__init__(env, lag_s=lag_s, **kwargs)


class NoisyHuman(TrackingHuman):
    """Tracks a reference perturbed by correlated noise (intention uncertainty)."""

    def __init__(self, env, noise_deg: float = 3.0, **kwargs):
        super().__init__(env, noise_deg=noise_deg, **kwargs)


class LazyHuman(TrackingHuman):
    """Tracks the reference but never exceeds ``effort`` of its strength at any joint, leaving the rest to the SRL.

    At the default 0.3 it does not rise from the chair alone but does with the scripted SRL. (Scaling the tracking
    torque instead does not make a lazy human: the PD's error grows until it makes up the difference.)"""

    def __init__(self, env, effort: float = 0.3, **kwargs):
        super().__init__(env, effort=effort, **kwargs)


HUMAN_POLICIES = {"healthy": TrackingHuman, "weak": WeakHuman, "delayed": DelayedHuman, "noisy": NoisyHuman,
                  "lazy": LazyHuman}


def make_human_policy(name: str, env, **kwargs) -> TrackingHuman:
    """The scripted human ``name`` (one of :data:`HUMAN_POLICIES`) for ``env``; kwargs as its class."""
    if name not in HUMAN_POLICIES:
        import difflib

        hint = difflib.get_close_matches(str(name), list(HUMAN_POLICIES), n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ValueError(f"unknown scripted human {name!r}{extra} (valid: {', '.join(HUMAN_POLICIES)})")
    return HUMAN_POLICIES[name](env, **kwargs)
