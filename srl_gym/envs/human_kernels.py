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


@njit(cache=True)
def gait_human_torque(M, v0, q0, qpos, qvel, bias, passive, q_ref, qd_ref, qdd_ref, prm, tz, vz, pelvis_ref,
                      srl_force, phases, foot_force, hip, xpos, xmat, xanchor, xaxis, feet, joints, tau):
    """The treadmill human's six leg torques before its strength limits (`GaitFollowEnv._human_torque`'s law): the
    computed-torque PD of both legs (as `computed_torque_pd`, ``held`` = 0) minus the stance legs' body-weight
    support J^T (F_x, 0, F_z) at each foot's rolling support point, F_z = F x the leg's load share,
    F = m (g + zdd_ref + w_z^2 e_z + 2 w_z de_z) - ``srl_force``, F_x = F_z l_x / max(l_z, 0.2) along the line to
    the hip. ``prm`` = (w, w_z, m, g, contact_on, contact_off, load_ramp, contact_force_min, heel, foot,
    ankle_height, roll_end); ``pelvis_ref`` = (z, zd, zdd); ``phases`` = (right, left) clock phases; ``foot_force``
    the feet's vertical contact forces [N]; ``feet`` their body ids and ``joints`` the six hinge ids (three per
    leg, in dof order). J's columns of the leg's hinges are axis x (point - anchor) (what ``mj_jac`` gives for a
    hinge). Writes ``tau`` (6,)."""
    n = len(q_ref)
    w = prm[0]
    acc = np.empty(n)
    for j in range(n):
        acc[j] = qdd_ref[j] + (w * w) * (q_ref[j] - qpos[q0 + j]) + (2.0 * w) * (qd_ref[j] - qvel[v0 + j])
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += M[v0 + i, v0 + j] * acc[j]
        tau[i] = s + bias[v0 + i] - passive[v0 + i]
    wz, mass, g = prm[1], prm[2], prm[3]
    z, zd = qpos[tz], qvel[vz]
    F = mass * (g + pelvis_ref[2] + wz * wz * (pelvis_ref[0] - z) + 2.0 * wz * (pelvis_ref[1] - zd)) - srl_force
    if F <= 0.0:
        return
    on, off, ramp, fmin = prm[4], prm[5], prm[6], prm[7]
    shares = np.zeros(2)
    for k in range(2):
        x = phases[k] % 1.0
        load = min(max(min((x - on) / ramp, (off - x) / ramp), 0.0), 1.0)
        if foot_force[k] > fmin:
            shares[k] = load
    total = shares[0] + shares[1]
    if total <= 0.0:
        return
    heel, foot, ankle_h, roll_end = prm[8], prm[9], prm[10], prm[11]
    point = np.empty(3)
    for k in range(2):
        if shares[k] == 0.0:
            continue
        b = feet[k]
        roll = min(max(((phases[k] % 1.0) - on) / (off - on), 0.0), 1.0)
        lx0, lz0 = -heel + roll * roll_end * foot, -ankle_h  # the support point in the foot frame (y = 0)
        for r in range(3):
            point[r] = xpos[b, r] + (xmat[b, 3 * r] * lx0 + xmat[b, 3 * r + 2] * lz0)
        lx, lz = hip[0] - point[0], hip[2] - point[2]
        fk = F * (shares[k] / total)
        fx = fk * (lx / max(lz, 0.2))
        for c in range(3):
            jid = joints[3 * k + c]
            ax, ay, az = xaxis[jid, 0], xaxis[jid, 1], xaxis[jid, 2]
            dx, dy, dz = point[0] - xanchor[jid, 0], point[1] - xanchor[jid, 1], point[2] - xanchor[jid, 2]
            jx = ay * dz - az * dy  # (axis x (point - anchor)), its x and z rows
            jz = ax * dy - ay * dx
            tau[3 * k + c] -= jx * fx + jz * fk


@njit(cache=True)
def nearest_grid_index(grid, half_sq, a, b, w):
    """argmin_i |grid_i - x|^2 = argmin_i (half_sq_i - grid_i . x), half_sq = |grid_i|^2 / 2, of the feature vector
    x = (a, b) * w (elementwise; the first index on a tie, as ``np.argmin``): the gait phase estimators' lookup
    over their limit-cycle grids (a = angles, b = velocities, w = the features' weights)."""
    na = len(a)
    best, arg = np.inf, 0
    for i in range(grid.shape[0]):
        s = 0.0
        for j in range(grid.shape[1]):
            x = (a[j] if j < na else b[j - na]) * w[j]
            s += grid[i, j] * x
        v = half_sq[i] - s
        if v < best:
            best, arg = v, i
    return arg


@njit(cache=True)
def pd_feedforward(K, D, q_ref, qd_ref, ff, effort, qpos, qvel, qadr, vadr, limits, tau):
    """tau = effort ff + K (q_ref - q) + D (qd_ref - qd), clipped to ``limits`` (n, 2) = (lower, upper) per joint,
    q = qpos[qadr], qd = qvel[vadr] (the seated WELiBot human's arm: a PD about its reference with a share of its
    own inverse-dynamics feed-forward). Writes ``tau`` (n,)."""
    n = len(q_ref)
    e = np.empty(n)
    ed = np.empty(n)
    for j in range(n):
        e[j] = q_ref[j] - qpos[qadr[j]]
        ed[j] = qd_ref[j] - qvel[vadr[j]]
    for i in range(n):
        kp = 0.0
        kd = 0.0
        for j in range(n):
            kp += K[i, j] * e[j]
            kd += D[i, j] * ed[j]
        t = (effort * ff[i] + kp) + kd
        lo, hi = limits[i, 0], limits[i, 1]
        tau[i] = lo if t < lo else (hi if t > hi else t)
