"""Switch the SRL's joint motors between torque motors and PD servos in a compiled model (the action modes of
`srl_gym.envs.actuation`). Only actuator parameters of ``MjModel`` change; the model's structure does not."""

from __future__ import annotations

import mujoco
import numpy as np


def set_torque_motors(model: mujoco.MjModel, actuators: np.ndarray, peak: np.ndarray) -> None:
    """force = ctrl, ctrl limited to +-peak [N m] (how the scenes are built)."""
    a = np.asarray(actuators, int)
    model.actuator_gaintype[a] = mujoco.mjtGain.mjGAIN_FIXED
    model.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_NONE
    model.actuator_gainprm[a, :] = 0.0
    model.actuator_gainprm[a, 0] = 1.0
    model.actuator_biasprm[a, :] = 0.0
    model.actuator_ctrllimited[a] = 1
    model.actuator_ctrlrange[a] = np.stack([-peak, peak], axis=1)
    model.actuator_forcelimited[a] = 1
    model.actuator_forcerange[a] = np.stack([-peak, peak], axis=1)


def set_pd_servos(model: mujoco.MjModel, actuators: np.ndarray, kp: np.ndarray, kd: np.ndarray,
                  peak: np.ndarray) -> None:
    """force = kp (ctrl - q) - kd qd, clipped to +-peak [N m]: a PD loop evaluated by MuJoCo at every physics step
    (the damping term implicitly with the ``implicitfast`` integrator); ``ctrl`` is the position set point, not
    limited (it carries the bias compensation, see `srl_gym.envs.actuation`)."""
    a = np.asarray(actuators, int)
    model.actuator_gaintype[a] = mujoco.mjtGain.mjGAIN_FIXED
    model.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_AFFINE
    model.actuator_gainprm[a, :] = 0.0
    model.actuator_gainprm[a, 0] = kp
    model.actuator_biasprm[a, :] = 0.0
    model.actuator_biasprm[a, 1] = -np.asarray(kp, float)
    model.actuator_biasprm[a, 2] = -np.asarray(kd, float)
    model.actuator_ctrllimited[a] = 0
    model.actuator_forcelimited[a] = 1
    model.actuator_forcerange[a] = np.stack([-peak, peak], axis=1)
