"""The scripted humans' per-step torque laws as compiled kernels (numba, cached on disk; imported by the env modules,
i.e. by ``gym.make``, never by ``import srl_gym``).

An env step of the light scenes costs a few tens of microseconds of physics; the same law written as ~20 numpy calls
on 3-vectors cost as much again (each call ~1 us). A kernel reads MuJoCo's arrays in place (the dense inertia from
``mj_fullM``, ``qpos``, ``qvel``, ``qfrc_bias``, ``qfrc_passive``) and does the same arithmetic in one call; results
agree with the numpy form to round-off (another summation order of the inertia product). The lumped STS human's
share of a torque between its legs (`split_sides`) is here too: scalar rules per joint, one call.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MAX_SHARE = 0.7  # the stronger leg carries at most this share of a lumped torque (`split_sides_into`)


@njit(cache=True)
def computed_torque_pd(M, v0, q0, qpos, qvel, bias, passive, q_ref, qd_ref, qdd_ref, w, held, w_hold, blend, tau):
    """tau = M_hh (qdd_ref + w^2 e + 2 w de) + bias_h - passive_h with e = q_ref - q, de = qd_ref - qd, over the human's
    n = len(q_ref) consecutive dofs (velocity address ``v0``, position address ``q0``; ``M`` the dense nv x nv
    inertia). For ``blend`` < 1 the first ``held`` joints blend into a posture hold,
    tau_j <- blend tau_j + (1 - blend) [M_hh (w_hold^2 e + 2 w_hold de)_{first held, others 0}]_j (the seated STS
    human's knee and ankle). Writes ``tau`` (n,) (an output buffer: no array is returned, returning one costs as
    much as the arithmetic)."""
    n = len(q_ref)
    acc = np.empty(n)
    hold = np.zeros(n)
    for j in range(n):
        e = q_ref[j] - qpos[q0 + j]
        ed = qd_ref[j] - qvel[v0 + j]
        acc[j] = qdd_ref[j] + (w * w) * e + (2.0 * w) * ed
        if j < held:
            hold[j] = (w_hold * w_hold) * e + (2.0 * w_hold) * ed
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


@njit(cache=True)
def split_sides_into(tau, limits_right, limits_left, max_share, out):
    """Share a lumped (both-legs) joint torque between the legs: equally while both can, each leg clipped to
    its own strength (limits (J, 2) = lower, upper), and the stronger leg taking at most ``max_share`` of the
    total (a person with a weak leg shifts load to the other one, but only so far: lateral balance limits
    the asymmetry). Writes ``out`` (2, J): right, left."""
    ratio = max_share / (1.0 - max_share)
    for j in range(len(tau)):
        t = tau[j]
        pos = t >= 0.0
        mag = t if pos else -t
        cap_r = limits_right[j, 1] if pos else -limits_right[j, 0]
        cap_l = limits_left[j, 1] if pos else -limits_left[j, 0]
        half = 0.5 * mag
        r, lft = min(half, cap_r), min(half, cap_l)
        # a saturated leg: the other takes the rest, up to its own cap ...
        r_sat, l_sat = r < half, lft < half
        if r_sat and not l_sat:
            lft = min(mag - r, cap_l)
        elif l_sat and not r_sat:
            r = min(mag - lft, cap_r)
        # ... and the share limit: neither leg more than max_share of the total
        lft, r = min(lft, ratio * r), min(r, ratio * lft)
        sgn = 1.0 if pos else -1.0
        out[0, j], out[1, j] = sgn * r, sgn * lft


def split_sides(tau, limits_right: np.ndarray, limits_left: np.ndarray,
                max_share: float = MAX_SHARE) -> tuple[np.ndarray, np.ndarray]:
    """`split_sides_into` returning (right, left)."""
    tau = np.asarray(tau, dtype=np.float64)
    out = np.empty((2, len(tau)))
    split_sides_into(tau, np.asarray(limits_right, float), np.asarray(limits_left, float), float(max_share), out)
    return out[0], out[1]
