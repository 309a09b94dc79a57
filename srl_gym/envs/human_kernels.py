"""The scripted humans' per-step torque laws as compiled kernels (numba, cached on disk; imported by the env modules,
i.e. by ``gym.make``, never by ``import srl_gym``).

An env step of the light scenes costs a few tens of microseconds of physics; the same law written as ~20 numpy calls
on 3-vectors cost as much again (each call ~1 us). A kernel reads MuJoCo's arrays in place (the dense inertia from
``mj_fullM``, ``qpos``, ``qvel``, ``qfrc_bias``, ``qfrc_passive``) and does the same arithmetic in one call; results
agree with the numpy form to round-off (another summation order of the inertia product).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def computed_torque_pd(M, v0, q0, qpos, qvel, bias, passive, q_ref, qd_ref, qdd_ref, w, held, w_hold, blend):
    """tau = M_hh (qdd_ref + w^2 e + 2 w de) + bias_h - passive_h with e = q_ref - q, de = qd_ref - qd, over the human's
    n = len(q_ref) consecutive dofs (velocity address ``v0``, position address ``q0``; ``M`` the dense nv x nv
    inertia). For ``blend`` < 1 the first ``held`` joints blend into a posture hold,
    tau_j <- blend tau_j + (1 - blend) [M_hh (w_hold^2 e + 2 w_hold de)_{first held, others 0}]_j (the seated STS
    human's knee and ankle)."""
    n = len(q_ref)
    acc = np.empty(n)
    hold = np.zeros(n)
    for j in range(n):
        e = q_ref[j] - qpos[q0 + j]
        ed = qd_ref[j] - qvel[v0 + j]
        acc[j] = qdd_ref[j] + (w * w) * e + (2.0 * w) * ed
        if j < held:
            hold[j] = (w_hold * w_hold) * e + (2.0 * w_hold) * ed
    tau = np.empty(n)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += M[v0 + i, v0 + j] * acc[j]
        tau[i] = s + bias[v0 + i] - passive[v0 + i]
    if blend < 1.0:
        for i in range(held):
            s = 0.0
            for j in range(held):
                s += M[v0 + i, v0 + j] * hold[j]
            tau[i] = blend * tau[i] + (1.0 - blend) * s
    return tau
