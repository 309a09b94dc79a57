"""Action modes of the SRL (DESIGN.md decision 11), the way robosuite offers controllers.

Every mode takes actions in [-1, 1] and never exceeds the motors' peak torques:

- ``"torque"``: each action is the joint torque as a fraction of the motor's peak torque.
- ``"joint_pd"``: each action is a joint position set point inside the joint's range (-1 = lower limit, 1 = upper
  limit; ``target_range`` for joints without limits), tracked by a PD loop evaluated by MuJoCo at every physics
  step (`srl_gym.models.actuators.set_pd_servos`)
  with the bias forces (gravity, Coriolis; ``qfrc_bias`` of the current state, refreshed every env step) fed
  forward, clipped to the peak torques. Gains: a critically damped (``damping_ratio``) second-order response of
  ``bandwidth_hz`` about the joint-space inertia at the reset posture, kp = I w^2, kd = 2 zeta I w, or fixed
  ``gains`` (kp, kd) where the joint inertia does not describe the load (a closed-loop mechanism moving a limb).
- ``"ee_delta"``: the actions move the end effector's goal by up to ``ee_step`` [m] per env step along each axis of
  the SRL base frame; the goal stays within ``ee_leash`` of the end effector. The goal is resolved into joint set
  points by damped least squares on the analytic Jacobian (``dq = J^T (J J^T + lambda^2 I)^-1 (goal - x)``) and
  tracked by the same PD loop.
"""

from __future__ import annotations

from typing import Protocol

import mujoco
import numpy as np

from srl_gym.envs.physics import JointGroup
from srl_gym.fastmath import clip
from srl_gym.models.actuators import set_pd_servos, set_torque_motors

ACTION_MODES = ("torque", "joint_pd", "ee_delta")


class EndEffector(Protocol):
    """What ``ee_delta`` needs of an end effector: its position in the SRL base frame and the analytic Jacobian of
    that position w.r.t. the actuated joints, at the current state."""

    dims: int

    def position(self) -> np.ndarray: ...

    def jacobian(self) -> np.ndarray: ...


class SRLActuation:
    """Actions in [-1, 1] -> the motor commands of ``joints`` in ``mode`` (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, joints: JointGroup, mode: str = "torque",
                 peak: np.ndarray | None = None, end_effector: EndEffector | None = None, bandwidth_hz: float = 4.0,
                 damping_ratio: float = 1.0, ee_step: float = 0.02, ee_leash: float = 0.1, damping: float = 0.05,
                 target_range: np.ndarray | None = None, gains: tuple | None = None):
        if mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}, got {mode!r}")
        if mode == "ee_delta" and end_effector is None:
            raise ValueError("action_mode 'ee_delta' needs an end effector")
        self.model, self.data, self.joints, self.mode = model, data, joints, mode
        self.peak = joints.peak if peak is None else np.asarray(peak, float)
        self.end_effector = end_effector
        self.w, self.zeta = 2.0 * np.pi * float(bandwidth_hz), float(damping_ratio)
        self.ee_step, self.ee_leash, self.damping = float(ee_step), float(ee_leash), float(damping)
        rng = joints.range if target_range is None else np.asarray(target_range, float)
        self.lo, self.hi = rng[:, 0].copy(), rng[:, 1].copy()
        if mode != "torque" and not np.all(self.hi > self.lo):
            raise ValueError(f"joint set points need a range per joint (low < high), got {rng.tolist()}")
        self.kp = self.kd = None
        self._fixed_gains = None if gains is None else tuple(np.broadcast_to(np.asarray(g, float), (len(joints),))
                                                             for g in gains)
        self.goal = None
        self.target = np.zeros(len(joints))
        if mode == "torque":
            set_torque_motors(model, joints.act, self.peak)
        self._M = np.zeros((model.nv, model.nv))

    @property
    def n(self) -> int:
        """Action dimensions of the SRL: one per joint, or one per end-effector axis."""
        return self.end_effector.dims if self.mode == "ee_delta" else len(self.joints)

    def calibrate(self) -> None:
        """PD gains from the joint-space inertia at the current state (the env calls it at its reset posture)."""
        if self.mode == "torque":
            return
        if self._fixed_gains is not None:
            self.kp, self.kd = (g.copy() for g in self._fixed_gains)
        else:
            mujoco.mj_fullM(self.model, self.data, self._M)
            inertia = np.diag(self._M)[self.joints.vadr]
            self.kp = inertia * self.w**2
            self.kd = 2.0 * self.zeta * inertia * self.w
        set_pd_servos(self.model, self.joints.act, self.kp, self.kd, self.peak)

    def reset(self) -> None:
        """Start of an episode: the end-effector goal at the end effector, the joint set points at the joints."""
        if self.mode == "torque":
            return
        if self.kp is None:
            self.calibrate()
        self.target = self.joints.q.copy()
        if self.mode == "ee_delta":
            self.goal = self.end_effector.position().copy()

    def targets(self, a: np.ndarray) -> np.ndarray:
        """Joint set points of an action [rad] (``joint_pd``, ``ee_delta``)."""
        a = clip(a, -1.0, 1.0)
        if self.mode == "joint_pd":
            return self.lo + 0.5 * (a + 1.0) * (self.hi - self.lo)
        ee = self.end_effector
        x = ee.position()
        self.goal = clip(self.goal + a * self.ee_step, x - self.ee_leash, x + self.ee_leash)
        J = ee.jacobian()
        dq = J.T @ np.linalg.solve(J @ J.T + self.damping**2 * np.eye(len(x)), self.goal - x)
        return clip(self.joints.q + dq, self.lo, self.hi)

    def normalized_targets(self, q: np.ndarray) -> np.ndarray:
        """The ``joint_pd`` action whose set points are ``q`` [rad] (clipped to [-1, 1])."""
        return clip(2.0 * (np.asarray(q, float) - self.lo) / (self.hi - self.lo) - 1.0, -1.0, 1.0)

    def apply(self, a: np.ndarray, extra_torque: np.ndarray | None = None) -> None:
        """Set the SRL's controls for action ``a``; ``extra_torque`` [N m] is added before the limits (motor
        noise)."""
        if self.mode == "torque":
            tau = clip(a, -1.0, 1.0) * self.peak
            if extra_torque is not None:
                tau = clip(tau + extra_torque, -self.peak, self.peak)
            self.data.ctrl[self.joints.asl] = tau
            return
        self.target = self.targets(a)
        comp = self.joints.bias if extra_torque is None else self.joints.bias + extra_torque
        self.data.ctrl[self.joints.act] = self.target + comp / self.kp

    def apply_zero(self) -> None:
        """No torque this step (an SRL not yet braced): ctrl 0, or in the PD modes the set point that makes the
        PD output zero (q + kd / kp qd)."""
        if self.mode == "torque":
            self.data.ctrl[self.joints.act] = 0.0
            return
        if self.kp is None:
            self.calibrate()
        self.data.ctrl[self.joints.act] = self.joints.q + self.kd / self.kp * self.joints.qd

    def torque_fraction(self) -> np.ndarray:
        """The torques the motors produced, as fractions of the peak torques (control costs use this in every
        mode)."""
        return self.joints.torque / self.peak
