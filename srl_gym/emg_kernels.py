"""The torque-share EMG proxy's warm-started single solve as one compiled kernel (numba, cached on disk).

`srl_gym.emg.EMGProxy` solves min sum a^2 s.t. M a = tau, a >= 0 on its dual, a = max(0, M^T lam) with lam the
maximiser of lam^T tau - 1/2 |max(0, M^T lam)|^2 - rho/2 |lam|^2 (module docstring of `srl_gym.emg`). An env
step solves one torque vector from the previous step's dual point and active set; this kernel does that solve:

1. primal-dual active-set steps from the previous active set S: on S the dual is quadratic and its maximiser is
   lam = (M_S M_S^T + rho I)^-1 tau (a Cholesky solve of the J x J system), S <- {M^T lam >= 0} until it
   repeats (one or two steps between env steps), accepted when the torque residual is within the tolerance;
2. otherwise the safeguarded semismooth Newton ascent with backtracking from the previous dual point.

It replaces per-step numpy code whose cost was ~30 array calls at ~1 us each; the batched solver (a torque
series at an episode's end) stays in numpy. Results agree with that numpy path to round-off (other summation
order, a Cholesky solve instead of a cached inverse); a given input always gives the same output. numba compiles
the kernel on the first call in a fresh checkout (a few seconds) and caches it beside this file (or in its user
cache directory where this one is read-only).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from srl_gym.box_qp import _cholesky_solve, _mt_dot

ACTIVE_SET_STEPS = 6  # active-set steps before the Newton iteration takes over


@njit(cache=True)
def _active_hessian(M, on, ridge):
    """M diag(on) M^T + ridge I (J x J)."""
    J, N = M.shape
    H = np.zeros((J, J))
    for i in range(N):
        if on[i]:
            for j in range(J):
                mj = M[j, i]
                if mj != 0.0:
                    for k in range(J):
                        H[j, k] += mj * M[k, i]
    for j in range(J):
        H[j, j] += ridge
    return H


@njit(cache=True)
def _dual(lam, tau, z, ridge):
    """lam.tau - 1/2 |max(0, z)|^2 - ridge/2 |lam|^2 with z = M^T lam."""
    s = 0.0
    for j in range(len(lam)):
        s += lam[j] * tau[j] - 0.5 * ridge * lam[j] * lam[j]
    for i in range(len(z)):
        if z[i] > 0.0:
            s -= 0.5 * z[i] * z[i]
    return s


@njit(cache=True)
def torque_share_step(M, tau, lam, active, has_active, ridge, tol, max_iter):
    """One warm-started solve: returns z = M^T lam (the unclipped activations, (N,)) and writes the new dual point
    into ``lam`` and the new active set {z >= 0} into ``active`` (both in place; ``has_active`` False = a cold
    start, no active set yet)."""
    J, N = M.shape
    z = np.empty(N)
    x = np.empty(J)
    if has_active:
        S = active.copy()
        tt = 0.0
        for j in range(J):
            tt += tau[j] * tau[j]
        for _ in range(ACTIVE_SET_STEPS):
            H = _active_hessian(M, S, ridge)
            if not _cholesky_solve(H, tau, x):
                break
            _mt_dot(x, M, z)
            same = True
            for i in range(N):
                if (z[i] >= 0.0) != S[i]:
                    same = False
            if same:  # round-off guard: the residual within the tolerance (2-norms)
                gg = 0.0
                for j in range(J):
                    g = tau[j]
                    for k in range(J):
                        g -= H[j, k] * x[k]
                    gg += g * g
                if gg > tol * tol * max(tt, 1.0):
                    break
                lam[:] = x
                active[:] = S
                return z
            for i in range(N):
                S[i] = z[i] >= 0.0
    # the safeguarded Newton ascent from the previous dual point
    big = 0.0
    for j in range(J):
        if abs(tau[j]) > big:
            big = abs(tau[j])
    limit = tol * max(big, 1.0)
    lm = lam.copy()
    g = np.empty(J)
    on = np.empty(N, dtype=np.bool_)
    zc = np.empty(N)
    for _ in range(max_iter):
        _mt_dot(lm, M, z)
        for i in range(N):
            on[i] = z[i] >= 0.0
        gmax = 0.0
        for j in range(J):
            t = tau[j] - ridge * lm[j]
            for i in range(N):
                if z[i] > 0.0:
                    t -= M[j, i] * z[i]
            g[j] = t
            if abs(t) > gmax:
                gmax = abs(t)
        if gmax <= limit:
            break
        H = _active_hessian(M, on, ridge)
        step = np.empty(J)
        if not _cholesky_solve(H, g, step):
            step = np.linalg.solve(H, g)
        d0 = _dual(lm, tau, z, ridge)
        t = 1.0
        cand = lm.copy()
        while t > 1e-9:
            for j in range(J):
                cand[j] = lm[j] + t * step[j]
            _mt_dot(cand, M, zc)
            if _dual(cand, tau, zc, ridge) >= d0 - 1e-12 * abs(d0):
                break
            t *= 0.5
        if t <= 1e-9:
            break
        lm[:] = cand
    _mt_dot(lm, M, z)
    for i in range(N):
        active[i] = z[i] >= 0.0
    lam[:] = lm
    return z


@njit(cache=True)
def torque_share_select(M, tau, cols, full, mus, lam, active, has_active, ridge, tol, max_iter):
    """The env step's solve in one call: the torques ``tau`` of the env's joints written into the proxy's joint
    vector ``full`` at ``cols`` (its other entries stay zero), :func:`torque_share_step`, and the activations of the
    muscles ``mus`` clipped to [0, 1]. ValueError for a wrong number of torques or a non-finite one (the solve
    reads one value per column and numba does no bounds checks)."""
    if len(tau) != len(cols):
        raise ValueError("wrong number of joint torques for this EMG proxy")
    s = 0.0
    for k in range(len(cols)):
        s += tau[k]
        full[cols[k]] = tau[k]
    if not np.isfinite(s):
        raise ValueError("joint torques contain NaN or inf")
    z = torque_share_step(M, full, lam, active, has_active, ridge, tol, max_iter)
    out = np.empty(len(mus))
    for k in range(len(mus)):
        v = z[mus[k]]
        out[k] = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
    return out
