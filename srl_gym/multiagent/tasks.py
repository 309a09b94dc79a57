"""Tasks of the human + SRL multi-agent env: each adapts one single-agent env class (the same physics, model builder
and metrics) to two agents.

An adapter owns the single-agent env (``core``) and says what the human agent observes and commands, how its action
becomes joint torque, and which numbers are its effort, task progress and success. The SRL agent keeps the core
env's own observation, action and task reward. Adding a task (e.g. ``"gait"`` once ``srl_gym/GaitFollow-v0``
exists) is one adapter class and one entry of :data:`TASKS`.

Human action -> torque (both tasks): ``a`` in [-1, 1] per joint is a fraction of the strength limit in the
direction of ``a``: tau = a x upper limit for a >= 0, |a| x lower limit for a < 0 (MVC torque x strength factor of
the side, per direction). The built-in tracking controller of the core env therefore maps to an action inside the
box, and no action can exceed the human's strength.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numba import njit

from srl_gym.fastmath import clip


@njit(cache=True)
def _clip_unit(x):
    """x clipped to [-1, 1], NaN kept (as ``np.minimum(np.maximum(x, -1), 1)``)."""
    return x if x != x else (-1.0 if x < -1.0 else (1.0 if x > 1.0 else x))


@njit(cache=True)
def _torque_from_action(a, lower, upper):
    out = np.empty(len(a))
    for j in range(len(a)):
        x = _clip_unit(a[j])
        out[j] = x * upper[j] if x >= 0.0 else -x * lower[j]
    return out


@njit(cache=True)
def _action_from_torque(tau, lower, upper):
    out = np.empty(len(tau))
    for j in range(len(tau)):
        t = tau[j]
        out[j] = _clip_unit(t / upper[j] if t >= 0.0 else -t / lower[j])
    return out


def torque_from_action(a: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Normalised action in [-1, 1] -> torque between ``lower`` (< 0) and ``upper`` (> 0) [N m]: a x upper for
    a >= 0, |a| x lower below (one compiled call; the same values as the numpy form
    ``np.where(a >= 0, a * upper, -a * lower)`` of the clipped action)."""
    return _torque_from_action(np.asarray(a, dtype=np.float64), lower, upper)


def action_from_torque(tau: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Inverse of :func:`torque_from_action`, clipped to [-1, 1] (a torque beyond the strength saturates)."""
    return _action_from_torque(np.asarray(tau, dtype=np.float64), lower, upper)


class TaskAdapter:
    """Interface of a multi-agent task (see the module docstring). ``core`` is the single-agent env."""

    name: str = ""
    max_cycles: int = 0
    #: seconds per step are the core env's ``dt``; the number of reference angles the noisy human perturbs
    n_ref: int = 0

    def __init__(self, core):
        self.core = core
        self.human_action_space: spaces.Box
        self.human_observation_space: spaces.Box
        self.lower: np.ndarray
        self.upper: np.ndarray

    # ------------------------------------------------------------------ human agent
    def human_obs(self) -> np.ndarray:
        raise NotImplementedError

    def step_kwargs(self, a_human: np.ndarray) -> dict[str, Any]:
        """Keyword arguments of ``core.step`` that apply the human's action."""
        raise NotImplementedError

    def tracking_action(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """The core env's built-in human controller as an action: reference tracking, optionally of the reference
        ``lag_s`` s late and shifted by ``ref_offset`` [rad] (scripted humans of `srl_gym.multiagent.humans`)."""
        raise NotImplementedError

    def side_scale(self, side: str, factor: float) -> np.ndarray:
        """Per action dimension, the fraction of the full strength left when ``side`` has strength ``factor``."""
        raise NotImplementedError

    # ------------------------------------------------------------------ metrics
    @staticmethod
    def effort(info: dict) -> tuple[float, float]:
        """Mean EMG proxy over the task's reported muscle groups, with the SRL and without it (the core env's
        ``emg`` and ``emg_unassisted``)."""
        emg, emg_u = info["emg"].values(), info["emg_unassisted"].values()
        return sum(emg) / len(emg), sum(emg_u) / len(emg_u)

    def progress(self, info: dict) -> float:
        raise NotImplementedError

    @staticmethod
    def success(info: dict) -> bool:
        return bool(info.get("is_success", False))

    #: the scripted SRL controller of this task (``"module:Class"`` in `agents.scripted`, resolved on demand)
    scripted_entry_point: str = ""

    def scripted_srl(self):
        """The suite's scripted SRL controller for this task (`agents.scripted`), built on the core env."""
        from srl_gym.policy import load_entry_point

        return load_entry_point(self.scripted_entry_point)(self.core)


class SitToStandTask(TaskAdapter):
    """``srl_gym/SitToStand-v0`` (`srl_gym.envs.sit_to_stand.SitToStandEnv`, kwargs passed through).

    Human action (3): lumped ankle, knee, hip torques of both legs as fractions of the two legs' summed strength;
    the env shares them between the legs and clips each leg to its own strength (``split_sides``), exactly as for
    its built-in human. Human observation (17): ankle/knee/hip angles and velocities, their reference angles and
    velocities, time / reference end time, hip (x, z), CoM x [m], SRL braced flag. Progress: hip height from seated
    (0) to standing (1).
    """

    name = "sit_to_stand"
    max_cycles = 350
    n_ref = 3
    scripted_entry_point = "agents.scripted:STSSupportAgent"

    def __init__(self, core):
        super().__init__(core)
        right, left = core.strength_limits("right"), core.strength_limits("left")
        self.lower = right[:, 0] + left[:, 0]
        self.upper = right[:, 1] + left[:, 1]
        self.human_action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.human_observation_space = spaces.Box(-np.inf, np.inf, shape=(17,), dtype=np.float64)
        self._human_obs = np.zeros(17)
        self.hip_z0, self.hip_z1 = core.seated_and_standing_hip_height()

    def human_obs(self) -> np.ndarray:
        e = self.core
        p = e.physics
        d, h = p.data, p.human
        o = self._human_obs  # filled in place (one array call per entry group), returned as a copy
        o[0:3] = d.qpos[h.qsl]
        o[3:6] = d.qvel[h.vsl]
        q_ref, qd_ref, _ = e.reference_at(e.k)
        o[6:9] = q_ref
        o[9:12] = qd_ref
        o[12] = e.k * e.dt / e.ref.end_time
        o[13:15] = e.hip_position()
        o[15] = e.com_x()
        o[16] = float(e.braced)
        return o.copy()

    def step_kwargs(self, a_human: np.ndarray) -> dict[str, Any]:
        return {"human_torque": torque_from_action(a_human, self.lower, self.upper)}

    def tracking_action(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        e = self.core
        k = max(e.k - int(round(lag_s / e.dt)), 0)
        return action_from_torque(e.human_tracking_torque(k, ref_offset), self.lower, self.upper)

    def side_scale(self, side: str, factor: float) -> np.ndarray:
        """The lumped joints belong to both legs: the weak leg keeps ``factor`` of its strength (direction of
        extension, the upper limit, which standing up needs)."""
        other = "left" if side == "right" else "right"
        e = self.core
        return (e.strength_limits(other)[:, 1] + factor * e.strength_limits(side)[:, 1]) / self.upper

    def progress(self, info: dict) -> float:
        z = float(self.core.hip_position()[1])
        return float(clip((z - self.hip_z0) / (self.hip_z1 - self.hip_z0), 0.0, 1.0))


class HandoverTask(TaskAdapter):
    """Handover (`srl_gym.envs.handover.HandoverEnv`, kwargs passed through).

    Human action (22): the 21 joint torques (``core.physics.human`` order) as fractions of each joint's strength,
    then the right hand's grip (-1 open .. 1 closed). Human observation (69): joint angles (21), velocities (21),
    the reference posture (21), object relative to the hand centre (3) [m], grip command (1), 1 if the object
    touches the hand (1), time / raise time (1). Progress: 1 - tanh(5 d) of the object-hand distance d [m].
    """

    name = "handover"
    max_cycles = 500
    scripted_entry_point = "agents.scripted:HandoverSRLAgent"

    def __init__(self, core):
        super().__init__(core)
        h = core.physics.human
        self.lower = h.torque_limits[:, 0].copy()
        self.upper = h.torque_limits[:, 1].copy()
        n = len(h)
        self.n_ref = n
        self.human_action_space = spaces.Box(-1.0, 1.0, shape=(n + 1,), dtype=np.float32)
        self.human_observation_space = spaces.Box(-np.inf, np.inf, shape=(3 * n + 6,), dtype=np.float64)

    def human_obs(self) -> np.ndarray:
        e = self.core
        h = e.physics.human
        hand = e.hand_position()
        return np.concatenate([h.q, h.qd, e.human_reference, e.object_position() - hand, [e.grip],
                               [float(e.object_touches_hand())], [e.time / e.raise_time]]).astype(np.float64)

    def step_kwargs(self, a_human: np.ndarray) -> dict[str, Any]:
        return {"human_torque": torque_from_action(a_human[:-1], self.lower, self.upper),
                "human_grip": 0.5 * (float(clip(a_human[-1], -1.0, 1.0)) + 1.0)}

    def tracking_action(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        e = self.core
        ref = e.human_reference if lag_s == 0.0 else e.hand_reference(max(e.time - lag_s, 0.0))
        if ref_offset is not None:
            ref = ref + ref_offset
        a = action_from_torque(e.human_control(ref), self.lower, self.upper)
        return np.append(a, 2.0 * e.grip_rule() - 1.0)

    def side_scale(self, side: str, factor: float) -> np.ndarray:
        suffix = "_r" if side == "right" else "_l"
        scale = np.array([factor if j.endswith(suffix) else 1.0 for j in self.core.physics.human.names])
        return np.append(scale, factor if side == "right" else 1.0)  # the gripping hand is the right one

    def progress(self, info: dict) -> float:
        return float(1.0 - np.tanh(5.0 * info["object_to_hand"]))


class GaitTask(TaskAdapter):
    """``srl_gym/GaitFollow-v0`` (`srl_gym.envs.gait_follow.GaitFollowEnv`, kwargs passed through).

    Human action (6): right hip, knee, ankle, then left, as fractions of each joint's strength (MVC x strength of
    its side, per direction); the env applies them instead of its built-in human (``step(..., human_torque=)``).
    Human observation (29): leg angles and velocities, their reference angles and velocities at the human's own gait
    clock, pelvis height and vertical velocity, sin/cos of the right leg's clock phase, the SRL foot's vertical GRF /
    body weight. Progress: 1 while walking (not fallen), 0 after a fall.
    """

    name = "gait"
    max_cycles = 1000
    n_ref = 6
    scripted_entry_point = "agents.scripted:GaitReplayAgent"

    def __init__(self, core):
        super().__init__(core)
        lim = core.strength_limits()
        self.lower = lim[:, 0].copy()
        self.upper = lim[:, 1].copy()
        self.human_action_space = spaces.Box(-1.0, 1.0, shape=(6,), dtype=np.float32)
        self.human_observation_space = spaces.Box(-np.inf, np.inf, shape=(29,), dtype=np.float64)
        self._human_obs = np.zeros(29)

    def human_obs(self) -> np.ndarray:
        e = self.core
        p = e.physics
        d, h = p.data, p.human
        pr, _, q_ref, qd_ref, _, _ = e.reference_now()  # the reference at the clock phases, tabulated
        o = self._human_obs  # filled in place, returned as a copy
        o[0:6] = d.qpos[h.qsl]
        o[6:12] = d.qvel[h.vsl]
        o[12:18] = q_ref
        o[18:24] = qd_ref
        o[24], o[25] = p.pelvis_height()
        o[26], o[27] = np.sin(2 * np.pi * pr), np.cos(2 * np.pi * pr)
        o[28] = e.contacts["srl"] / e.body_weight
        return o.copy()

    def step_kwargs(self, a_human: np.ndarray) -> dict[str, Any]:
        return {"human_torque": torque_from_action(a_human, self.lower, self.upper)}

    def tracking_action(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        return action_from_torque(self.core.human_tracking_torque(lag_s, ref_offset), self.lower, self.upper)

    def side_scale(self, side: str, factor: float) -> np.ndarray:
        return np.array([factor] * 3 + [1.0] * 3 if side == "right" else [1.0] * 3 + [factor] * 3)

    def progress(self, info: dict) -> float:
        return 0.0 if info.get("fallen") else 1.0


# The human's effort and the SRL's assistance reward (`human_srl_v0`) use the unassisted EMG every step.
def _make_sit_to_stand(**kwargs):
    from srl_gym.envs.sit_to_stand import SitToStandEnv

    return SitToStandTask(SitToStandEnv(**{"unassisted_emg": "step", **kwargs}))


def _make_handover(**kwargs):
    from srl_gym.envs.handover import HandoverEnv

    return HandoverTask(HandoverEnv(**{"unassisted_emg": "step", **kwargs}))


def _make_gait(**kwargs):
    from srl_gym.envs.gait_follow import GaitFollowEnv

    return GaitTask(GaitFollowEnv(**{"unassisted_emg": "step", **kwargs}))


#: task name -> the single-agent env class the task drives (its kwargs are the view's too)
CORE_ENVS = {
    "sit_to_stand": "srl_gym.envs.sit_to_stand:SitToStandEnv",
    "gait": "srl_gym.envs.gait_follow:GaitFollowEnv",
    "handover": "srl_gym.envs.handover:HandoverEnv",
}

#: task name -> factory(**core env kwargs) -> adapter
TASKS = {
    "sit_to_stand": _make_sit_to_stand,
    "gait": _make_gait,
    "handover": _make_handover,
}


def make_task(task: str, **kwargs) -> TaskAdapter:
    """The adapter of ``task``; an unknown name raises ValueError listing the valid ones."""
    if task not in TASKS:
        import difflib

        hint = difflib.get_close_matches(str(task), list(TASKS), n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ValueError(f"human_srl_v0: unknown task {task!r}{extra} (valid tasks: {', '.join(TASKS)})")
    return TASKS[task](**kwargs)
