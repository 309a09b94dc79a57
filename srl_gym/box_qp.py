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
def length_gradient(ten_J, jsel, jrow, jcol, C, ccol, signs, nu):
    """G = dL/dq (nu muscles, n_coordinates): the muscles' rows of MuJoCo's sparse tendon Jacobian (its entries
    ``jsel``, at muscle rows ``jrow`` and used-dof columns ``jcol``) times the chain-rule matrix C (used dofs x
    independent coordinates; row c has its one nonzero in column ``ccol[c]``: 1 for an independent coordinate,
    the polynomial's derivative for a coupled one), column j times ``signs[j]``."""
    G = np.zeros((nu, C.shape[1]))
    for k in range(len(jsel)):
        c = jcol[k]
        j = ccol[c]
        G[jrow[k], j] += ten_J[jsel[k]] * C[c, j]
    for i in range(nu):
        for j in range(C.shape[1]):
            G[i, j] *= signs[j]
    return G


@njit(cache=True)
def _rot3(x, y, z, angle):
    """Rotation matrix about the unit axis (x, y, z) by ``angle`` [rad] (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = c + x * x * C, x * y * C - z * s, x * z * C + y * s
    R[1, 0], R[1, 1], R[1, 2] = y * x * C + z * s, c + y * y * C, y * z * C - x * s
    R[2, 0], R[2, 1], R[2, 2] = z * x * C - y * s, z * y * C + x * s, c + z * z * C
    return R


@njit(cache=True)
def shoulder_coordinates(qs, axes, perm, perm_sign, plane0, floor, Q, lo, hi):
    """srl_gym's shoulder (flex, abd, rot) hinges ``qs`` [rad] about the rows of ``axes`` -> MyoArm's (plane of
    elevation, elevation, axial rotation) by the Y-X-Y decomposition of the humerus orientation R = R1 R2 R3,
    expressed in MyoArm's basis (Rb = P R P^T, P the signed permutation ``perm``, ``perm_sign``); within ``floor``
    [rad] of an elevation of 0 or pi the plane is undefined: ``plane0`` (pure flexion) is taken and the elevation
    kept ``floor`` away from the gimbal lock. The axial rotation
    is moved by 2 pi into [lo, hi] where that lands in the range. Returns (angles (3,), E (3, 3)): E's columns are
    the hinges' current axes in the MyoArm world (``Q`` maps srl_gym's torso frame into it)."""
    R1 = _rot3(axes[0, 0], axes[0, 1], axes[0, 2], qs[0])
    R12 = R1 @ _rot3(axes[1, 0], axes[1, 1], axes[1, 2], qs[1])
    R = R12 @ _rot3(axes[2, 0], axes[2, 1], axes[2, 2], qs[2])
    Rb = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Rb[i, j] = perm_sign[i] * perm_sign[j] * R[perm[i], perm[j]]
    v = Rb[1, 1]
    e = np.arccos(-1.0 if v < -1.0 else (1.0 if v > 1.0 else v))
    if np.sin(e) < floor:  # arm hanging or straight up: the plane of elevation is undefined; take the flexion plane
        p = plane0
        if e < floor:
            e = floor
        elif e > np.pi - floor:  # straight up (flexion or abduction of pi, the ranges' ends): off the gimbal lock
            e = np.pi - floor
    else:
        p = np.arctan2(Rb[0, 1], Rb[2, 1])
    cp, sp = np.cos(p), np.sin(p)
    phi = np.arctan2(cp * Rb[0, 2] - sp * Rb[2, 2], cp * Rb[0, 0] - sp * Rb[2, 0])  # row 0 of Ry(p)^T Rb
    ang = np.empty(3)
    ang[0], ang[1] = p, e
    rot = phi + p
    for cand in (rot, rot - 2.0 * np.pi, rot + 2.0 * np.pi):  # the axial rotation into its range, if it can be
        if lo <= cand <= hi:
            rot = cand
            break
    ang[2] = rot
    E = np.empty((3, 3))  # columns: axis 1, R1 axis 2, R12 axis 3 (the hinges' current axes, srl_gym torso frame)
    for i in range(3):
        E[i, 0] = axes[0, i]
        E[i, 1] = R1[i, 0] * axes[1, 0] + R1[i, 1] * axes[1, 1] + R1[i, 2] * axes[1, 2]
        E[i, 2] = R12[i, 0] * axes[2, 0] + R12[i, 1] * axes[2, 1] + R12[i, 2] * axes[2, 2]
    return ang, Q @ E


@njit(cache=True)
def rotate_shoulder_block(G, jacr, used, C, E, k):
    """Columns k..k+2 of the length gradient G, from MyoArm's three shoulder coordinates to srl_gym's hinges:
    G_k <- G_k A^-1 E with A (3 x 3) the humerus angular velocity per MyoArm coordinate (``jacr`` at the ``used``
    dofs, through the chain rule C) and E the hinges' axes; False if A is singular (G untouched)."""
    A = np.zeros((3, 3))
    for r in range(3):
        for c in range(len(used)):
            jv = jacr[r, used[c]]
            if jv != 0.0:
                for j in range(3):
                    A[r, j] += jv * C[c, j]
    a, b, c_ = A[0, 0], A[0, 1], A[0, 2]
    d, e, f = A[1, 0], A[1, 1], A[1, 2]
    g, h, i = A[2, 0], A[2, 1], A[2, 2]
    co = np.empty((3, 3))  # the adjugate
    co[0, 0], co[0, 1], co[0, 2] = e * i - f * h, c_ * h - b * i, b * f - c_ * e
    co[1, 0], co[1, 1], co[1, 2] = f * g - d * i, a * i - c_ * g, c_ * d - a * f
    co[2, 0], co[2, 1], co[2, 2] = d * h - e * g, b * g - a * h, a * e - b * d
    det = a * co[0, 0] + b * co[1, 0] + c_ * co[2, 0]
    if abs(det) < 1e-300:
        return False
    X = (co / det) @ E
    for m in range(G.shape[0]):
        g0, g1, g2 = G[m, k], G[m, k + 1], G[m, k + 2]
        for j in range(3):
            G[m, k + j] = g0 * X[0, j] + g1 * X[1, j] + g2 * X[2, j]
    return True


MJ_MINVAL = 1e-15  # MuJoCo's mjMINVAL (the floor of its divisions)


@njit(cache=True)
def muscle_force_multiples(G, qd, ten_length, tendon, prm, bprm, lr0, L0, L0b):
    """Each muscle's maximal active force FL(l) FV(v) and passive force FP(l) as multiples of F0 (row 0, row 1 of
    the (2, N) result): MuJoCo's muscle model (``mju_muscleGain`` / ``mju_muscleBias`` of mujoco 4.0.1, checked
    against them in the tests) at the tendon lengths ``ten_length[tendon]`` and the velocities G qd (G = dL/dq;
    qd = 0 for the isometric force), with each muscle's ``gainprm`` row ``prm`` (its optimal fibre length ``L0``)
    for the active force and its ``biasprm`` row ``bprm`` (``L0b``) for the passive force, ``lr0`` the start of
    its length range; the passive force is a multiple of the gain's F0 (MyoArm's supraspinatus has a bias F0 of
    its own)."""
    N = len(tendon)
    out = np.empty((2, N))
    for i in range(N):
        vel = 0.0
        for j in range(G.shape[1]):
            vel += G[i, j] * qd[j]
        lmin, lmax, vmax, fvmax = prm[i, 4], prm[i, 5], prm[i, 6], prm[i, 8]
        L = prm[i, 0] + (ten_length[tendon[i]] - lr0[i]) / max(MJ_MINVAL, L0[i])
        V = vel / max(MJ_MINVAL, L0[i] * vmax)
        a, b = 0.5 * (lmin + 1.0), 0.5 * (1.0 + lmax)
        if L < lmin or L > lmax:  # force-length: two half-parabolas each side of the optimum (1 at L = 1)
            FL = 0.0
        elif L <= a:
            x = (L - lmin) / max(MJ_MINVAL, a - lmin)
            FL = 0.5 * x * x
        elif L <= 1.0:
            x = (1.0 - L) / max(MJ_MINVAL, 1.0 - a)
            FL = 1.0 - 0.5 * x * x
        elif L <= b:
            x = (L - 1.0) / max(MJ_MINVAL, b - 1.0)
            FL = 1.0 - 0.5 * x * x
        else:
            x = (lmax - L) / max(MJ_MINVAL, lmax - b)
            FL = 0.5 * x * x
        y = fvmax - 1.0  # force-velocity: 0 at V <= -1, 1 at V = 0, fvmax when lengthening fast
        if V <= -1.0:
            FV = 0.0
        elif V <= 0.0:
            FV = (V + 1.0) * (V + 1.0)
        elif V <= y:
            FV = fvmax - (y - V) * (y - V) / max(MJ_MINVAL, y)
        else:
            FV = fvmax
        out[0, i] = FL * FV
        Lb = bprm[i, 0] + (ten_length[tendon[i]] - lr0[i]) / max(MJ_MINVAL, L0b[i])
        bb = 0.5 * (1.0 + bprm[i, 5])
        k = bprm[i, 7] * (bprm[i, 2] / prm[i, 2])
        if Lb <= 1.0:  # passive: half-quadratic to (1 + lmax) / 2, linear beyond
            out[1, i] = 0.0
        elif Lb <= bb:
            x = (Lb - 1.0) / max(MJ_MINVAL, bb - 1.0)
            out[1, i] = k * 0.5 * x * x
        else:
            x = (Lb - bb) / max(MJ_MINVAL, bb - 1.0)
            out[1, i] = k * (0.5 + x)
    return out
