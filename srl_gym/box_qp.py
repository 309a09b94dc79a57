"""The musculoskeletal EMG proxy's static optimisation as one compiled kernel (numba, cached on disk).

For one sample: min 1/2 |a|^2 + 1/(2 rho) |s|^2  s.t.  M a + s = b, 0 <= a <= 1 (M: (J, N), J joints, N muscles),
solved on its dual (a = clip(M^T lam, 0, 1)) by a semismooth Newton ascent with an exact line search, warm-started
from the previous call's dual point, then solved exactly on the active set it found (`srl_gym.musculoskeletal`'s
module docstring has the method; `docs/paper_mapping.md`, section "Musculoskeletal EMG proxy", its choices).

Why compiled: the problems are small (J <= 10, N <= 80) and a numpy implementation spends its time in per-call
overhead (~30 array calls per Newton iteration at ~1 us each; 130 us per env step for both legs). The kernel
computes the same quantities in plain loops. Results agree with the former numpy implementation to round-off (the
sums run in another order), and a given input always gives the same output.

Compile cost: the first call in a fresh checkout compiles the kernel (a few seconds) and writes it to numba's
on-disk cache (``__pycache__`` beside this file, or numba's user cache directory when that is read-only); later
processes, worker processes included, load it from there. numba is imported only when the musculoskeletal EMG
model is used.
"""

from __future__ import annotations

import numpy as np
from numba import njit

RIDGE = 1e-10  # dual ridge in MVC-normalised units: the reserve's quadratic penalty is 1 / RIDGE
FEASIBLE_RIDGE_RESIDUAL = 1e-8  # max |rho lam| (MVC-normalised) under which the free muscles span every joint
CONTINUATION = (1e-2, 1e-4, 1e-6, 1e-8)  # ridges walked down to RIDGE when the warm-started Newton stalls
MAX_ITER = 12  # warm-started Newton iterations before the continuation restart


@njit(cache=True)
def _cholesky_solve(H, g, x):
    """x = H^-1 g for a symmetric positive definite H (J x J) by Cholesky; False (x untouched) if H is not
    positive definite."""
    n = H.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = H[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    y = np.empty(n)
    for i in range(n):
        t = g[i]
        for k in range(i):
            t -= L[i, k] * y[k]
        y[i] = t / L[i, i]
    for i in range(n - 1, -1, -1):
        t = y[i]
        for k in range(i + 1, n):
            t -= L[k, i] * x[k]
        x[i] = t / L[i, i]
    return True


@njit(cache=True)
def _spd_solve(H, g):
    """H^-1 g: Cholesky, or LU when H is not positive definite."""
    x = np.empty(len(g))
    if _cholesky_solve(H, g, x):
        return x
    return np.linalg.solve(H, g)


@njit(cache=True)
def _mt_dot(lam, M, out):
    """out = M^T lam (N,)."""
    J, N = M.shape
    for i in range(N):
        t = 0.0
        for j in range(J):
            t += lam[j] * M[j, i]
        out[i] = t


@njit(cache=True)
def _clip01(z, out):
    for i in range(len(z)):
        v = z[i]
        out[i] = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)


@njit(cache=True)
def _dual_at(lam, b, z, a, rho):
    """D(lam) from z = M^T lam and a = clip(z, 0, 1): lam.b - sum psi(z) - rho/2 |lam|^2 with sum psi(z) =
    a.(z - a/2) (0 below 0, z^2/2 inside, z - 1/2 above 1)."""
    s = 0.0
    for j in range(len(lam)):
        s += lam[j] * b[j] - 0.5 * rho * lam[j] * lam[j]
    for i in range(len(z)):
        s -= a[i] * (z[i] - 0.5 * a[i])
    return s


@njit(cache=True)
def _line_max(lam, d, z, w, b, rho):
    """Exact maximiser t > 0 of the concave piecewise-quadratic D(lam + t d) (z = M^T lam, w = M^T d). Its
    derivative is c0 - c1 t - sum_i w_i clip(z_i + t w_i, 0, 1): piecewise linear, muscle i adding slope -w_i^2
    while z_i + t w_i is inside [0, 1]; walk the sorted kinks to its zero."""
    N = len(z)
    c1 = 0.0
    s0 = 0.0
    for j in range(len(d)):
        c1 += d[j] * d[j]
        s0 += d[j] * (b[j] - rho * lam[j])
    c1 *= rho
    lo = np.empty(N)
    hi = np.empty(N)
    w2 = np.empty(N)
    m = 0
    for i in range(N):
        wi = w[i]
        if wi == 0.0:
            continue
        zi = z[i]
        s0 -= (0.0 if zi < 0.0 else (1.0 if zi > 1.0 else zi)) * wi
        t0, t1 = -zi / wi, (1.0 - zi) / wi
        a_, b_ = (t0, t1) if t0 < t1 else (t1, t0)
        if a_ < 0.0:
            a_ = 0.0
        if b_ > a_:  # muscle i is inside the band for t in (a_, b_), t >= 0
            lo[m], hi[m], w2[m] = a_, b_, wi * wi
            m += 1
    events = np.empty(2 * m)
    dslope = np.empty(2 * m)
    for k in range(m):
        events[k], dslope[k] = lo[k], w2[k]
        events[m + k], dslope[m + k] = hi[k], -w2[k]
    order = np.argsort(events, kind="mergesort")
    t_prev, v_prev, sl = 0.0, s0, c1  # D' and -D'' just after the last event passed
    for k in range(2 * m):
        te = events[order[k]]
        v = v_prev - sl * (te - t_prev)  # D' at this event
        if v <= 0.0:  # the zero of D' lies on the segment before this event
            return t_prev + v_prev / sl if sl > 0.0 else te
        t_prev, v_prev = te, v
        sl += dslope[order[k]]
    # past the last kink only the ridge curves D
    if c1 > 0.0:
        return t_prev + v_prev / c1
    return t_prev if t_prev > 1.0 else 1.0


@njit(cache=True)
def _newton(M, b, lam0, rho, max_iter):
    """Semismooth Newton ascent on the concave dual D(lam) = lam.b - sum psi(M^T lam) - rho/2 |lam|^2 of the ridge
    problem; a full step that keeps the active set lands on its exact optimum (D is quadratic on each active set),
    otherwise an exact line search along the step. Returns (lam, z, Hf, converged), Hf = M_free M_free^T of the
    final active set."""
    J, N = M.shape
    lam = lam0.copy()
    z = np.empty(N)
    _mt_dot(lam, M, z)
    a = np.empty(N)
    _clip01(z, a)
    zc = np.empty(N)
    ac = np.empty(N)
    Hf = np.zeros((J, J))
    r = np.empty(J)
    have_d = False
    d_lam = 0.0
    for _ in range(max_iter):
        Hf[:, :] = 0.0
        for i in range(N):  # the free muscles: 0 <= z_i <= 1
            if z[i] >= 0.0 and not z[i] > 1.0:
                for j in range(J):
                    mj = M[j, i]
                    for k in range(j + 1):
                        Hf[j, k] += mj * M[k, i]
        for j in range(J):
            for k in range(j):
                Hf[k, j] = Hf[j, k]
        H = Hf.copy()
        for j in range(J):
            H[j, j] += rho
            t = b[j] - rho * lam[j]
            for i in range(N):
                t -= M[j, i] * a[i]
            r[j] = t
        step = _spd_solve(H, r)
        _mt_dot(step, M, zc)
        same = True
        for i in range(N):
            zc[i] += z[i]
            if (zc[i] >= 0.0) != (z[i] >= 0.0) or (zc[i] > 1.0) != (z[i] > 1.0):
                same = False
        if same:
            return lam + step, zc, Hf, True
        cand = lam + step
        _clip01(zc, ac)
        if not have_d:
            d_lam = _dual_at(lam, b, z, a, rho)
            have_d = True
        d_cand = _dual_at(cand, b, zc, ac, rho)
        if d_cand >= d_lam:  # the unit step ascends: take it
            lam = cand
            z, zc = zc, z
            a, ac = ac, a
            d_lam = d_cand
            continue
        t = _line_max(lam, step, z, zc - z, b, rho)
        if not t > 0.0:
            return lam, z, Hf, False
        lam = lam + t * step
        _mt_dot(lam, M, z)
        _clip01(z, a)
        have_d = False
    return lam, z, Hf, False


@njit(cache=True)
def _polish(M, b, z):
    """Exact solution on the active set of the dual point z = M^T lam: saturated muscles (z > 1) at 1, inactive
    ones (z < 0) at 0, the free ones from their normal equations; the part of the torque their columns cannot span
    is the reserve s (exactly 0 when they span every joint). Returns (a, s)."""
    J, N = M.shape
    c = b.copy()
    H = np.zeros((J, J))
    for i in range(N):
        if z[i] > 1.0:
            for j in range(J):
                c[j] -= M[j, i]
        elif z[i] >= 0.0:
            for j in range(J):
                for k in range(J):
                    H[j, k] += M[j, i] * M[k, i]
    mu, V = np.linalg.eigh(H)
    tol = 1e-12 * max(mu[J - 1], 1e-300)
    lam_r = np.zeros(J)
    s = np.zeros(J)
    for k in range(J):
        p = 0.0
        for j in range(J):
            p += V[j, k] * c[j]
        if mu[k] > tol:
            for j in range(J):
                lam_r[j] += V[j, k] * (p / mu[k])
        else:
            for j in range(J):
                s[j] += V[j, k] * p
    a = np.zeros(N)
    for i in range(N):
        if z[i] > 1.0:
            a[i] = 1.0
        elif z[i] >= 0.0:
            t = 0.0
            for j in range(J):
                t += lam_r[j] * M[j, i]
            a[i] = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    return a, s


@njit(cache=True)
def solve_box_qp(M, b, lam, rho=RIDGE, max_iter=MAX_ITER):
    """min 1/2 |a|^2 + 1/(2 rho) |s|^2  s.t.  M a + s = b, 0 <= a <= 1, for one sample (M: (J, N)) from the dual
    point lam (not written). Returns (a, s, lam), lam being the warm start of the next call.

    As rho -> 0 this is the lexicographic problem (smallest reserve, then min sum a^2). When the muscles produce b
    (|rho lam| <= FEASIBLE_RIDGE_RESIDUAL) one solve without the ridge on the active set found gives the exact
    solution and s = 0; otherwise the exact active-set polish splits b into what the free muscles span and the
    reserve. Should the warm-started Newton not settle within ``max_iter`` iterations, it restarts from lam = 0 on
    a ridge continuation (1e-2 ... RIDGE, each stage from the previous one's lam). Should even that end off an
    active set (never seen in the tests), whatever M a misses of b goes to the reserve, so M a + s = b holds in
    every case."""
    J, N = M.shape
    lam, z, Hf, ok = _newton(M, b, lam, rho, max_iter)
    if not ok:
        lam = np.zeros(J)
        for r in (CONTINUATION[0], CONTINUATION[1], CONTINUATION[2], CONTINUATION[3], rho):
            lam, z, Hf, ok = _newton(M, b, lam, r, 50)
    big = 0.0
    for j in range(J):
        if abs(lam[j]) > big:
            big = abs(lam[j])
    if ok and rho * big <= FEASIBLE_RIDGE_RESIDUAL:  # feasible: one exact solve on the active set
        c = b.copy()
        for i in range(N):
            if z[i] > 1.0:
                for j in range(J):
                    c[j] -= M[j, i]
        lam_e = np.empty(J)
        if _cholesky_solve(Hf, c, lam_e):  # lam_e M is the ridge optimum's z to ~rho |lam|: clipping keeps the set
            a = np.empty(N)
            _mt_dot(lam_e, M, a)
            _clip01(a, a)
            return a, np.zeros(J), lam
    a, s = _polish(M, b, z)
    if not ok:
        for j in range(J):
            t = b[j]
            for i in range(N):
                t -= M[j, i] * a[i]
            s[j] = t
    return a, s, lam


@njit(cache=True)
def solve_static_optimisation(r, flv, fp, tau, sigma, inv_sigma, ka, kp, passive, group_matrix, lam):
    """One sample of the static optimisation from the unscaled geometry: r (N, J) moment arms, flv, fp (N,) the
    active (FL FV) and passive (FP) force multiples of F0; ka, kp (N,) the human's active and passive F0 times the
    length scale; tau (J,) [N m]; sigma (J,) the joints' MVC [N m], inv_sigma = 1 / sigma. Forms
    M = R^T diag(F_max) / sigma and b = (tau - tau_passive) / sigma and solves the box QP. Returns (muscles (N,),
    groups, reserve (J,) [N m], passive torque (J,) [N m], next lam)."""
    N, J = r.shape
    M = np.empty((J, N))
    tp = np.zeros(J)
    for j in range(J):
        for i in range(N):
            M[j, i] = r[i, j] * inv_sigma[j] * (flv[i] * ka[i])
    if passive:
        for j in range(J):
            t = 0.0
            for i in range(N):
                t += r[i, j] * (fp[i] * kp[i])
            tp[j] = t
    b = np.empty(J)
    for j in range(J):
        b[j] = (tau[j] - tp[j]) * inv_sigma[j]
    a, s, lam_next = solve_box_qp(M, b, lam)
    G = group_matrix.shape[0]
    groups = np.zeros(G)
    for g in range(G):
        t = 0.0
        for i in range(N):
            t += group_matrix[g, i] * a[i]
        groups[g] = t
    reserve = np.empty(J)
    for j in range(J):
        reserve[j] = s[j] * sigma[j]
    return a, groups, reserve, tp, lam_next



# ------------------------------------------------------------------------------------------ geometry glue
@njit(cache=True)
def set_myo_posture(qi, lo, hi, base_qpos, ind_qadr, dep_qadr, dep_k, dep_x0, dep_base, c1, c2, c3, c4, dep_2c2,
                    dep_3c3, dep_flat, qpos, C):
    """The MyoSuite posture of the independent coordinates ``qi`` (clamped to [lo, hi] in place): ``qpos`` = the
    reference posture with qi at ``ind_qadr`` and every equality-coupled coordinate at ``dep_qadr`` set to
    q_dep0 + c0 + c1 x + ... + c4 x^4 (``dep_base`` = q_dep0 + c0), x = qi[dep_k] - dep_x0 (MuJoCo's
    joint-equality polynomial, Horner), and its derivative d q_dep / d qi written into the chain-rule matrix ``C``
    at the flat positions ``dep_flat``."""
    for k in range(len(qi)):
        v = qi[k]
        qi[k] = lo[k] if v < lo[k] else (hi[k] if v > hi[k] else v)
    qpos[:] = base_qpos
    for k in range(len(qi)):
        qpos[ind_qadr[k]] = qi[k]
    Cf = C.reshape(-1)
    for i in range(len(dep_k)):
        x = qi[dep_k[i]] - dep_x0[i]
        qpos[dep_qadr[i]] = dep_base[i] + x * (c1[i] + x * (c2[i] + x * (c3[i] + x * c4[i])))
        Cf[dep_flat[i]] = c1[i] + x * (dep_2c2[i] + x * (dep_3c3[i] + x * 4 * c4[i]))


@njit(cache=True)
def length_gradient(ten_J, jsel, jrow, jcol, C, signs, nu):
    """G = dL/dq (nu muscles, n_coordinates): the muscles' rows of MuJoCo's sparse tendon Jacobian (its entries
    ``jsel``, at muscle rows ``jrow`` and used-dof columns ``jcol``) times the chain-rule matrix C (used dofs x
    independent coordinates), column j times ``signs[j]``."""
    n_used, n_ind = C.shape
    G = np.zeros((nu, n_ind))
    for k in range(len(jsel)):
        v = ten_J[jsel[k]]
        i, c = jrow[k], jcol[k]
        for j in range(n_ind):
            cj = C[c, j]
            if cj != 0.0:
                G[i, j] += v * cj
    for i in range(nu):
        for j in range(n_ind):
            G[i, j] *= signs[j]
    return G
