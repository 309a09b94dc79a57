"""Population-batched Monte-Carlo workspaces and minimum-volume enclosing ellipsoids for the design study.

Two facts make a whole population cheap (``bench/static_metrics.py`` measures the stages):

1. **Affine workspaces.** With common random numbers (one set of joint samples for every design) and shared
   joint axes, the SRL tool point and every joint centre are affine in the link lengths: the product of
   exponentials (Huo eq. 5) applied to axis points that sit at depths l1 + ... + l_k below the pivot gives
   p(theta) = P0(theta) + sum_k l_k P_k(theta). :class:`AffineWorkspace` computes P0..P4 once from
   :func:`srl_gym.kinematics.forward_kinematics` (exact, the map is affine) and a population's points and
   floor mask (Huo Fig. 9) are one small matrix product each.
2. **Core sets.** The MVEE of Huo eq. (10) depends only on a few support points. :func:`mvee_population`
   starts from the extreme points along fixed directions, solves the dual problem
   max log det(sum u_i q_i q_i^T) on that candidate set by a batched primal-dual interior-point method (all sets
   of the population at once; the Newton system is solved through its rank-n(n+1)/2 structure, Woodbury), then
   checks every point of every set and adds the violators, until every point satisfies
   (p - c)^T A (p - c) <= 1 + tol (Kumar & Yildirim, JOTA 126, 2005: the MVEE of a core set that encloses
   every point is the MVEE of the set). The result agrees with :func:`srl_gym.ellipsoid.mvee` to the
   tolerance (``tests/design_loop/test_fast_workspace.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from srl_gym.design import DESIGN_LB, DESIGN_UB
from srl_gym.ellipsoid import DegenerateWorkspaceError, Ellipsoid
from srl_gym.human import Human
from srl_gym.kinematics import forward_kinematics, joint_heights, srl_chain
from srl_gym.robot import Mode, SRLStructure
from srl_gym.workspace import floor_height, sample_stream, uniform_joint_samples


# ------------------------------------------------------------------------------------ workspaces
@dataclass(frozen=True)
class AffineWorkspace:
    """Monte-Carlo workspace of one SRL mode as an affine function of the link lengths (Huo eq. 7).

    ``theta`` (N, J) are the joint samples (the same for every design); ``P`` (5, d, N) and ``H`` (5, J + 1, N)
    the constant and per-link terms of the tool points (coordinates ``coords`` of the pelvis frame,
    coordinate-major) and of the joint/tool heights.
    """

    mode: Mode
    theta: np.ndarray
    P: np.ndarray
    H: np.ndarray
    coords: tuple[int, ...]
    floor_z: float
    contact_offset: float
    floor: bool
    checked_joints: tuple[int, ...] = ()

    @classmethod
    def build(cls, structure: SRLStructure, human: Human, mode: Mode, n_samples: int, seed: int,
              floor: bool = True, ranges: np.ndarray | None = None,
              coords: tuple[int, ...] = (0, 1, 2)) -> AffineWorkspace:
        """Samples and affine terms; ``ranges`` (J, 2) [rad] overrides the free joints' ranges of ``mode``."""
        base = np.array([*(DESIGN_LB[:4] + 0.1), 0.0])
        X = np.repeat(base[None], 5, axis=0)
        for k in range(4):
            X[k + 1, k] += 0.1
        chain = srl_chain(X, structure, human, mode)
        if ranges is not None:
            r = np.asarray(ranges, float)
            if r.shape != (chain.n_joints, 2) or np.any(r[:, 0] >= r[:, 1]):
                raise ValueError(f"joint ranges for {mode} mode must be {chain.n_joints} increasing (lo, hi) pairs, "
                                 f"got {r.tolist()}")
            chain = replace(chain, lower=r[:, 0].copy(), upper=r[:, 1].copy())
        rng = sample_stream(seed, "srl_upper" if mode == "upper" else "srl_lower")
        theta = uniform_joint_samples(chain.lower, chain.upper, n_samples, rng)
        pts = forward_kinematics(chain, theta)[..., list(coords)].transpose(0, 2, 1)  # (5, d, N)
        hts = joint_heights(chain, theta).transpose(0, 2, 1)  # (5, J + 1, N)
        # affine terms: per-link slopes from steps of 0.1 m, then the constant term at l = 0
        P = np.concatenate([pts[:1], (pts[1:] - pts[:1]) / 0.1])
        H = np.concatenate([hts[:1], (hts[1:] - hts[:1]) / 0.1])
        P[0] = pts[0] - np.tensordot(base[:4], P[1:], axes=1)
        H[0] = hts[0] - np.tensordot(base[:4], H[1:], axes=1)
        ee = structure.end_effectors[structure.mode(mode).end_effector]
        # joints that no design within the bounds can bring below the floor need no check (e.g. q1, q2)
        lowest = H[0] + np.minimum(DESIGN_LB[:4, None, None] * H[1:], DESIGN_UB[:4, None, None] * H[1:]).sum(axis=0)
        z0 = floor_height(human)
        check = tuple(j for j in range(H.shape[1] - 1) if lowest[j].min() < z0)
        return cls(mode, theta, np.ascontiguousarray(P), np.ascontiguousarray(H), tuple(coords), z0,
                   ee.contact_offset, floor, check)

    @property
    def n_samples(self) -> int:
        return self.theta.shape[0]

    def points(self, L: np.ndarray) -> np.ndarray:
        """Tool points (D, d, N), coordinate-major, of designs with link lengths ``L`` (D, 4), pelvis frame."""
        L = np.atleast_2d(L)
        _, d, N = self.P.shape
        out = (L @ self.P[1:].reshape(4, d * N)).reshape(len(L), d, N)
        out += self.P[0]
        return out

    def reachable(self, L: np.ndarray) -> np.ndarray:
        """Samples kept by the floor rule (every joint centre and the end effector above the floor), (D, N)."""
        L = np.atleast_2d(L)
        N = self.H.shape[2]
        if not self.floor:
            return np.ones((len(L), N), dtype=bool)
        rows = [*self.checked_joints, self.H.shape[1] - 1]
        Hs = self.H[:, rows]
        h = (L @ Hs[1:].reshape(4, len(rows) * N)).reshape(len(L), len(rows), N)
        h += Hs[0]
        ok = h[:, -1] - self.contact_offset >= self.floor_z
        for j in range(len(rows) - 1):
            ok &= h[:, j] >= self.floor_z
        return ok


# ------------------------------------------------------------------------------------------ MVEE
def _directions(d: int) -> np.ndarray:
    """Unit directions whose extreme points seed the core set: 13 in 3-D (axes, face and body diagonals),
    8 in 2-D (every 22.5 deg)."""
    if d == 2:
        a = np.arange(8) * np.pi / 8
        return np.stack([np.cos(a), np.sin(a)], axis=1)
    v = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1),
         (1, 1, 1), (1, 1, -1), (1, -1, 1), (-1, 1, 1)]
    v = np.array(v, float)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _sym_features(W: np.ndarray) -> np.ndarray:
    """Psi (B, m, n(n+1)/2) with Psi_i . Psi_j = (W_i . W_j)^2 (the Hadamard square K o K has this rank)."""
    n = W.shape[-1]
    iu, ju = np.triu_indices(n)
    f = W[..., iu] * W[..., ju]
    f[..., iu != ju] *= np.sqrt(2.0)
    return f


def _max_step(v: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """Largest alpha in (0, 1] with v + alpha dv >= 0, per set."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(dv < 0, -v / dv, np.inf)
    return np.minimum(1.0, r.min(axis=1))


def _newton(rc, rd, ua, za, dinv, Psi, PsiT, S):
    """Newton direction (du, dz, dnu) of the primal-dual system for complementarity target ``rc``."""
    R = np.stack([rd + rc / ua, np.ones_like(rd)], axis=-1) * dinv[..., None]
    rhs = PsiT @ R
    try:
        y = np.linalg.solve(S, rhs)
    except np.linalg.LinAlgError:
        # S = I + Psi^T D Psi is SPD in exact arithmetic, but near the end (u_i, z_i ~ 1e-16) D spans ~16 decades
        # and S can be singular to working precision (seen with single-threaded BLAS): the symmetric pseudo-inverse
        # keeps the well-determined part of the step
        y = np.linalg.pinv(S, hermitian=True) @ rhs
    sol = R - dinv[..., None] * (Psi @ y)
    dnu = sol[..., 0].sum(axis=1) / sol[..., 1].sum(axis=1)
    du = sol[..., 0] - dnu[:, None] * sol[..., 1]
    return du, (rc - za * du) / ua, dnu


def _interior_point_mvee(Q: np.ndarray, u: np.ndarray, eps: float, mu_tol: float = 1e-13,
                         max_iter: int = 100) -> tuple[np.ndarray, int]:
    """Dual MVEE max log det(sum u_i q_i q_i^T), u in the simplex, by a batched primal-dual interior-point
    method with Mehrotra's predictor-corrector (as Sun & Freund, Oper. Res. 52, 2004, for this problem),
    until every set has max_i g_i <= n (1 + eps), g_i = q_i^T X(u)^-1 q_i, and complementarity
    u.z / m <= ``mu_tol`` (so the weights off the support are ~0 and those on it have g_i ~ n).

    ``Q`` (B, m, n): lifted candidates (p, 1); ``u`` (B, m): positive start. The Newton matrix K o K +
    diag(z / u) has K o K = Psi Psi^T of rank n (n + 1) / 2, so each step is an r x r solve (Woodbury).
    Returns the weights and the number of iterations.
    """
    B, m, n = Q.shape
    r = n * (n + 1) // 2
    eye_r = np.eye(r)
    u = u.copy()
    X = (Q * u[..., None]).transpose(0, 2, 1) @ Q
    g = ((Q @ np.linalg.inv(X)) * Q).sum(axis=-1)
    nu = g.max(axis=1) + 1.0
    z = nu[:, None] - g
    act = np.arange(B)
    for it in range(max_iter):
        Qa, ua, za, nua = Q[act], u[act], z[act], nu[act]
        X = (Qa * ua[..., None]).transpose(0, 2, 1) @ Qa
        W = Qa @ np.linalg.cholesky(np.linalg.inv(X))
        g = (W * W).sum(axis=-1)
        mu = (ua * za).sum(axis=1) / m
        # enclosing to eps and complementary to mu_tol (weights off the support ~ mu): primal and dual
        # optimality, as the away-step criterion of srl_gym.ellipsoid
        done = (g.max(axis=1) <= n * (1.0 + eps)) & (mu <= mu_tol)
        if done.all():
            return u, it
        keep = ~done
        act, Qa, ua, za, nua, g, mu, W = (v[keep] for v in (act, Qa, ua, za, nua, g, mu, W))
        Psi = _sym_features(W)
        rd = g + za - nua[:, None]
        dinv = ua / za
        PsiT = Psi.transpose(0, 2, 1)
        S = eye_r + (PsiT * dinv[:, None, :]) @ Psi
        sys_ = (rd, ua, za, dinv, Psi, PsiT, S)
        du, dz, _ = _newton(-ua * za, *sys_)  # predictor (affine scaling)
        a = np.minimum(_max_step(ua, du), _max_step(za, dz))[:, None]
        sigma = (((ua + a * du) * (za + a * dz)).sum(axis=1) / m / mu) ** 3
        du, dz, dnu = _newton((sigma * mu)[:, None] - ua * za - du * dz, *sys_)  # corrector
        a = 0.99 * np.minimum(_max_step(ua, du), _max_step(za, dz))
        ua = ua + a[:, None] * du
        u[act] = ua / ua.sum(axis=1, keepdims=True)
        z[act] = za + a[:, None] * dz
        nu[act] = nua + a * dnu
    raise RuntimeError(f"batched MVEE: interior point did not converge (eps={eps:g}, mu_tol={mu_tol:g}) in "
                       f"{max_iter} iterations")


@dataclass
class MVEEStats:
    rounds: int = 0
    newton_steps: int = 0
    candidates: int = 0


def mvee_population(points: np.ndarray, valid: np.ndarray | None = None, tol: float = 1e-7, add: int = 48,
                    max_rounds: int = 50, stats: MVEEStats | None = None) -> list[Ellipsoid]:
    """MVEE (Huo eq. 10) of every point set of a population: ``points`` (B, d, N) coordinate-major, set b being
    the columns ``points[b][:, valid[b]]``.

    Every point of every set ends with (p - c)^T A (p - c) <= 1 + tol, and the ellipsoid is the MVEE of a
    subset (the core set) to the same tolerance, so its volume is within a factor (1 + tol)^(d/2) of the
    minimum, as for :func:`srl_gym.ellipsoid.mvee`. Candidate sets may hold a point twice (its weight is then
    shared), which keeps every array of the population rectangular.
    """
    P = np.asarray(points, float)
    B, d, N = P.shape
    n = d + 1
    eps = tol * d / n
    if valid is not None:
        V = np.asarray(valid, bool)
        counts = V.sum(axis=1)
        if np.any(counts < n):
            b = int(np.argmin(counts))
            raise DegenerateWorkspaceError(f"set {b} has {counts[b]} points; a {d}-D ellipsoid needs >= {n}")
        shift = np.matmul(P, V[:, :, None].astype(float))[..., 0] / counts[:, None]
        # an excluded point is replaced by its set's centroid: inside every enclosing ellipsoid, never extreme
        P = np.where(V[:, None], P, shift[:, :, None])
    else:
        shift = P.mean(axis=2)
    # initial core set: extremes along the axes (all points) and along fixed directions (every 7th point)
    imax, imin = P.argmax(axis=2), P.argmin(axis=2)
    hi = np.take_along_axis(P, imax[:, :, None], axis=2)[..., 0]
    lo = np.take_along_axis(P, imin[:, :, None], axis=2)[..., 0]
    scale = np.maximum(hi - shift, shift - lo).max(axis=1)
    proj = _directions(d) @ P[:, :, ::7]  # (B, K, N / 7)
    idx = np.concatenate([imax, imin, 7 * proj.argmax(axis=2), 7 * proj.argmin(axis=2)], axis=1)  # (B, m)
    Pc = (np.take_along_axis(P, idx[:, None, :], axis=2) - shift[:, :, None]) / scale[:, None, None]
    sv = np.linalg.svd(Pc - Pc.mean(axis=2, keepdims=True), compute_uv=False)
    flat = sv[:, -1] <= 1e-9 * sv[:, 0]
    if flat.any():
        b = int(np.flatnonzero(flat)[0])
        raise DegenerateWorkspaceError(f"set {b}: the points span fewer than {d} dimensions; an enclosing {d}-D "
                                       f"ellipsoid would be flat")
    st = stats if stats is not None else MVEEStats()
    m = idx.shape[1]
    u = np.full((B, m), 1.0 / m)
    final_u: list = [None] * B
    final_pts: list = [None] * B
    active = np.arange(B)
    for _ in range(max_rounds):
        st.rounds += 1
        na, m = idx.shape
        st.candidates = max(st.candidates, m)
        u0 = 0.999 * u / u.sum(axis=1, keepdims=True) + 0.001 / m  # strictly positive
        sh, sc = shift[active], scale[active]
        Pa = P if na == B else P[active]
        Pc = (np.take_along_axis(Pa, idx[:, None, :], axis=2) - sh[:, :, None]) / sc[:, None, None]  # (na, d, m)
        Qc = np.concatenate([Pc.transpose(0, 2, 1), np.ones((na, m, 1))], axis=-1)  # (na, m, n)
        u, k = _interior_point_mvee(Qc, u0, eps)
        st.newton_steps += k
        # g of every point: q^T X^-1 q with q = ((p - shift) / scale, 1), a quadratic form in the raw p
        Y = np.linalg.inv((Qc * u[..., None]).transpose(0, 2, 1) @ Qc)
        A = Y[:, :d, :d] / sc[:, None, None] ** 2
        bvec = Y[:, :d, d] / sc[:, None]
        h = np.einsum("bij,bj->bi", A, sh)
        lin = bvec - h
        const = Y[:, d, d] - 2.0 * np.einsum("bi,bi->b", bvec, sh) + np.einsum("bi,bi->b", h, sh)
        AP = A @ Pa
        AP += 2.0 * lin[:, :, None]
        AP *= Pa
        g = AP.sum(axis=1)
        g += const[:, None]
        viol = (g > n * (1.0 + eps)).any(axis=1)
        ok = ~viol
        for i in np.flatnonzero(ok):
            final_u[active[i]], final_pts[active[i]] = u[i], Pc[i]
        if not viol.any():
            break
        # the sets still violated get their `add` most violated points (violators, or repeats of the worst)
        gv = g[viol]
        top = np.argpartition(-gv, add, axis=1)[:, :add] if N > add else np.argsort(-gv, axis=1)
        worst = np.argmax(gv, axis=1)
        is_viol = np.take_along_axis(gv, top, axis=1) > n * (1.0 + eps)
        top = np.where(is_viol, top, worst[:, None])
        idx = np.concatenate([idx[viol], top], axis=1)
        u = np.concatenate([u[viol], np.full(top.shape, 1.0 / idx.shape[1])], axis=1)
        active = active[viol]
    else:
        raise RuntimeError(f"batched MVEE: core set still grows after {max_rounds} rounds")
    out = []
    for b in range(B):
        ub, Pb = final_u[b], final_pts[b]  # (m_b,), (d, m_b) in the scaled coordinates
        c = Pb @ ub
        M = (Pb * ub) @ Pb.T - np.outer(c, c)
        out.append(Ellipsoid.from_shape(shift[b] + scale[b] * c, np.linalg.inv(M) / d / scale[b] ** 2,
                                        st.newton_steps, tol))
    return out
