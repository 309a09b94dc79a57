"""Minimum-volume enclosing ellipsoid (Huo eq. 10), its attributes (eq. 11) and the similarity
indices f1-f4 of two workspace ellipsoids (eqs. 12-15).

The MVEE is computed on the convex-hull vertices (the enclosing ellipsoid of a set equals that of its
hull) by the Wolfe-Atwood / Todd-Yildirim algorithm: Khachiyan's coordinate-ascent steps plus *away*
steps that take weight off the least-needed point, which gives linear convergence (Todd & Yildirim,
Discrete Appl. Math. 155, 2007; Kumar & Yildirim, JOTA 126, 2005). Each step is a rank-one update
(Sherman-Morrison), and many point sets (a population of designs) iterate together as one batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from srl_gym.errors import SRLGymError

#: Floor on the oblateness before taking its logarithm in f3 (a spheroid with a = b has Obl = 0).
OBLATENESS_FLOOR = 1e-6


class DegenerateWorkspaceError(SRLGymError, ValueError):
    """The points do not span the space (e.g. a planar set given in 3-D): no bounded-volume ellipsoid."""


@dataclass(frozen=True)
class Ellipsoid:
    """E = {p : (p - c)^T A (p - c) <= 1} in d = 2 or 3 dimensions.

    ``semi_axes`` r1 >= r2 >= r3 (Huo eq. 11: r_i = 1/sqrt(Q_ii) of svd(A)); ``axes[:, i]`` is the unit
    direction of r_i (sign arbitrary); ``volume`` is 4/3 pi r1 r2 r3 (eq. 15) or, for d = 2, the area.
    """

    center: np.ndarray
    shape: np.ndarray
    semi_axes: np.ndarray
    axes: np.ndarray
    iterations: int = 0
    tol: float = 0.0

    @classmethod
    def from_shape(cls, center: np.ndarray, A: np.ndarray, iterations: int = 0, tol: float = 0.0) -> Ellipsoid:
        """Attributes from the shape matrix by svd(A) = U Q V^T (Huo eq. 11)."""
        U, Q, _ = np.linalg.svd(A)
        r = 1.0 / np.sqrt(Q)
        order = np.argsort(-r)
        return cls(np.asarray(center, float), np.asarray(A, float), r[order], U[:, order], iterations, tol)

    @classmethod
    def from_axes(cls, center, semi_axes, axes) -> Ellipsoid:
        """Ellipsoid with given centre, semi-axis lengths and unit axis directions (columns)."""
        r = np.asarray(semi_axes, float)
        R = np.asarray(axes, float)
        A = R @ np.diag(1.0 / r**2) @ R.T
        return cls.from_shape(center, A)

    @property
    def dim(self) -> int:
        return int(self.center.shape[0])

    @property
    def volume(self) -> float:
        """4/3 pi r1 r2 r3 (Huo eq. 15); pi r1 r2 for an ellipse."""
        unit = 4.0 / 3.0 * math.pi if self.dim == 3 else math.pi
        return float(unit * np.prod(self.semi_axes))

    @property
    def major_axis(self) -> np.ndarray:
        """Unit vector along r1 (the semimajor axis O->A of Huo Fig. 4)."""
        return self.axes[:, 0]

    @property
    def oblateness(self) -> float:
        """Obl = e1 e2 = (a - b)(a - c) / a^2 (Huo eq. 14); for an ellipse the c -> 0 limit (a - b) / a."""
        a, b = self.semi_axes[0], self.semi_axes[1]
        c = self.semi_axes[2] if self.dim == 3 else 0.0
        return float((a - b) * (a - c) / a**2)

    def mahalanobis(self, points: np.ndarray) -> np.ndarray:
        """(p - c)^T A (p - c) for points (..., d): <= 1 inside."""
        d = np.asarray(points, float) - self.center
        return np.einsum("...i,ij,...j->...", d, self.shape, d)

    def as_dict(self) -> dict:
        return {
            "center": self.center.tolist(),
            "semi_axes": self.semi_axes.tolist(),
            "axes": self.axes.T.tolist(),
            "volume": self.volume,
            "oblateness": self.oblateness,
            "dim": self.dim,
            "iterations": self.iterations,
        }


# ------------------------------------------------------------------------------------------- MVEE
def _check_points(points: np.ndarray, rank_tol: float = 1e-9) -> np.ndarray:
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] not in (2, 3):
        raise ValueError(f"points must have shape (n, 2) or (n, 3), got {P.shape}")
    if not np.isfinite(P).all():
        raise ValueError("points contain NaN or inf")
    d = P.shape[1]
    if P.shape[0] < d + 1:
        raise DegenerateWorkspaceError(f"{P.shape[0]} points cannot enclose a {d}-D volume (need >= {d + 1})")
    s = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
    if s[-1] <= rank_tol * max(s[0], 1e-300):
        rank = int(np.sum(s > rank_tol * s[0]))
        raise DegenerateWorkspaceError(
            f"the {P.shape[0]} points span only {rank} of {d} dimensions (singular values {np.round(s, 6).tolist()}); "
            f"an enclosing {d}-D ellipsoid would be flat. Fit it in the subspace instead, e.g. "
            f"srl_gym.ellipsoid.plane_coordinates() for a planar workspace"
        )
    return P


def hull_vertices(points: np.ndarray) -> np.ndarray:
    """Convex-hull vertices of a point set (Qhull); falls back to all points if Qhull fails."""
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:
        return points


def mvee(points: np.ndarray, tol: float = 1e-7, max_iter: int = 50_000, use_hull: bool = True) -> Ellipsoid:
    """Minimum-volume enclosing ellipsoid of ``points`` (n, d), Huo eq. (10).

    Terminates when every point satisfies (p - c)^T A (p - c) <= 1 + tol and the weights are within the
    same tolerance of optimality (the away-step criterion), so the volume is within a factor
    (1 + tol)^(d/2) of the minimum. Planar sets in 3-D raise :class:`DegenerateWorkspaceError`.
    """
    return mvee_batch([points], tol=tol, max_iter=max_iter, use_hull=use_hull)[0]


def mvee_batch(
    point_sets: Sequence[np.ndarray], tol: float = 1e-7, max_iter: int = 50_000, use_hull: bool = True
) -> list[Ellipsoid]:
    """MVEE of several point sets of equal dimension at once (one vectorised iteration for all)."""
    if tol <= 0 or not np.isfinite(tol):
        raise ValueError(f"tol must be a positive number, got {tol!r}")
    sets = [_check_points(p) for p in point_sets]
    if not sets:
        return []
    d = sets[0].shape[1]
    if any(p.shape[1] != d for p in sets):
        raise ValueError("all point sets of a batch must have the same dimension")
    verts = [hull_vertices(p) if use_hull else p for p in sets]
    B, n = len(verts), d + 1
    m = max(v.shape[0] for v in verts)
    # Centre and scale each set for conditioning; the ellipsoid is mapped back at the end.
    shift = np.stack([v.mean(axis=0) for v in verts])
    scale = np.array([np.abs(v - s).max() for v, s in zip(verts, shift)])
    Q = np.zeros((B, m, n))
    mask = np.zeros((B, m), dtype=bool)
    for b, v in enumerate(verts):
        Q[b, : len(v), :d] = (v - shift[b]) / scale[b]
        mask[b, : len(v)] = True
    Q[..., d] = 1.0
    u = np.stack([_extremal_init(Q[b, :, :d], mask[b]) for b in range(B)])
    eps = tol * d / n  # g <= n (1 + eps)  <=>  (p - c)^T A (p - c) <= 1 + tol
    # Stage 1, all sets together, to a coarse tolerance (or to ``tol`` for sets that get there first).
    u, iters, ok = _wa_ty(Q, mask, u, max(eps, _COARSE * d / n), max_iter)
    if not ok.all():
        raise RuntimeError(f"MVEE did not reach the coarse tolerance {_COARSE} in {max_iter} iterations")
    out = []
    for b in range(B):
        Qb, ub = Q[b, mask[b]], u[b, mask[b]]
        # Stage 2, per set: active-set Newton on the support. A very large support (e.g. points all on
        # one ellipsoid, every point active) first gets coordinate steps, which converge fast there.
        extra, converged = 0, bool(ok[b]) and eps >= _COARSE * d / n
        if not converged and np.count_nonzero(ub) > _POLISH_MAX_SUPPORT:
            ubs, it2, ok2 = _wa_ty(Qb[None], np.ones((1, len(Qb)), bool), ub[None], eps, _POLISH_WARMUP)
            ub, extra, converged = ubs[0], int(it2[0]), bool(ok2[0])
            if not converged and np.count_nonzero(ub) > _POLISH_MAX_SUPPORT:
                ubs, it2, ok2 = _wa_ty(Qb[None], np.ones((1, len(Qb)), bool), ub[None], eps, max_iter)
                if not ok2[0]:
                    raise RuntimeError(f"MVEE did not converge to tol={tol} in {max_iter} iterations")
                ub, extra, converged = ubs[0], extra + int(it2[0]), True
        if not converged:
            ub, steps = _polish_active_set(Qb, ub, eps)
            extra += steps
        iters[b] += extra
        P = Qb[:, :d]
        c = ub @ P
        M = (P * ub[:, None]).T @ P - np.outer(c, c)
        A = np.linalg.inv(M) / d
        # back to the original coordinates: p = shift + scale * p'
        out.append(Ellipsoid.from_shape(shift[b] + scale[b] * c, A / scale[b] ** 2, int(iters[b]), tol))
    return out


def _wa_ty(
    Q: np.ndarray, mask: np.ndarray, u: np.ndarray, eps: float, max_iter: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Khachiyan steps toward the most violated point or away steps off the least needed one
    (Todd-Yildirim), batched over sets, until max(eps+, eps-) <= eps for every set.

    Returns the weights, the iterations each set took and which sets converged.
    """
    B, _, n = Q.shape
    u = u.copy()
    rows = np.arange(B)
    Xinv, g = _exact(Q, u)
    iters = np.zeros(B, dtype=int)
    done = np.zeros(B, dtype=bool)
    for it in range(1, max_iter + 1):
        gj_all = np.where(mask, g, -np.inf)
        j = np.argmax(gj_all, axis=1)
        gj = gj_all[rows, j]
        gk_all = np.where(mask & (u > 0), g, np.inf)
        k = np.argmin(gk_all, axis=1)
        gk = gk_all[rows, k]
        eps_plus, eps_minus = gj / n - 1.0, 1.0 - gk / n
        done |= np.maximum(eps_plus, eps_minus) <= eps
        if done.all():
            return u, iters, done
        iters[~done] = it
        toward = eps_plus >= eps_minus
        lam_fw = (gj - n) / (n * (gj - 1.0))
        uk = u[rows, k]
        mu_opt = (n - gk) / (n * (gk - 1.0))
        mu_cap = uk / (1.0 - uk)
        drop = ~toward & (mu_opt >= mu_cap)
        mu = np.minimum(mu_opt, mu_cap)
        lam = np.where(toward, lam_fw, -mu)
        lam = np.where(done, 0.0, lam)
        idx = np.where(toward, j, k)
        gi = np.where(toward, gj, gk)
        u *= (1.0 - lam)[:, None]
        u[rows, idx] += lam
        u[rows[drop & ~done], k[drop & ~done]] = 0.0
        # Sherman-Morrison update of X^-1 and g for X <- (1 - lam) X + lam q q^T.
        q = Q[rows, idx]
        a = lam / (1.0 - lam)
        Xq = np.einsum("bij,bj->bi", Xinv, q)
        w = np.einsum("bmi,bi->bm", Q, Xq)
        c = a / (1.0 + a * gi)
        inv1 = 1.0 / (1.0 - lam)
        g = (g - c[:, None] * w**2) * inv1[:, None]
        Xinv = (Xinv - c[:, None, None] * Xq[:, :, None] * Xq[:, None, :]) * inv1[:, None, None]
        if it % 200 == 0:  # refresh against round-off
            Xinv, g = _exact(Q, u)
    return u, iters, done


#: Tolerance of the vectorised first stage; the per-set active-set Newton polish takes it to ``tol``.
_COARSE = 1e-2
#: Supports larger than this get up to ``_POLISH_WARMUP`` coordinate steps before the Newton polish.
_POLISH_MAX_SUPPORT = 400
_POLISH_WARMUP = 5000


def _polish_active_set(Q: np.ndarray, u: np.ndarray, eps: float, max_outer: int = 200) -> tuple[np.ndarray, int]:
    """Finish the dual problem max log det(sum u_i q_i q_i^T), u in the simplex, to accuracy ``eps``.

    Newton steps on the current support S (KKT system with the simplex equality, a tiny ridge because
    the Hessian (K o K) is singular when |S| > n(n+1)/2), a step length that keeps
    the weights non-negative (a weight reaching zero leaves S), then the most violated point joins S
    by a Khachiyan step. Stops when g_i <= n (1 + eps) for every point and g_i >= n (1 - eps) on S.
    Returns the weights and the number of Newton steps taken.
    """
    n = Q.shape[1]
    u = u.copy()
    steps = 0
    for _ in range(max_outer):
        S = np.flatnonzero(u > 0)
        for _ in range(30):
            Qs, us = Q[S], u[S]
            Xinv = np.linalg.inv((Qs * us[:, None]).T @ Qs)
            K = Qs @ Xinv @ Qs.T
            gs = np.diag(K).copy()
            if gs.max() - gs.min() <= eps * n:
                break
            m = len(S)
            kkt = np.zeros((m + 1, m + 1))
            kkt[:m, :m] = K**2
            kkt[:m, m] = kkt[m, :m] = 1.0
            kkt[:m, :m] += 1e-12 * np.eye(m)  # (K o K) is singular when |S| > n (n + 1) / 2
            step = np.linalg.solve(kkt, np.append(gs, 0.0))[:m]
            neg = step < 0
            t = min(1.0, float(np.min(-us[neg] / step[neg]))) if neg.any() else 1.0
            f0 = np.linalg.slogdet((Qs * us[:, None]).T @ Qs)[1]
            slope = float(gs @ step)
            while t > 1e-12:
                trial = np.maximum(us + t * step, 0.0)
                if np.linalg.slogdet((Qs * trial[:, None]).T @ Qs)[1] >= f0 + 1e-4 * t * slope:
                    break
                t *= 0.5
            steps += 1
            if t <= 1e-12:
                break
            trial[trial < 1e-14] = 0.0
            u[S] = trial / trial.sum()
            S = np.flatnonzero(u > 0)
        Qs, us = Q[S], u[S]
        Xinv = np.linalg.inv((Qs * us[:, None]).T @ Qs)
        g = np.einsum("ij,jk,ik->i", Q, Xinv, Q)
        j = int(np.argmax(g))
        if g[j] <= n * (1.0 + eps) and g[S].min() >= n * (1.0 - eps):
            return u, steps
        if g[j] > n * (1.0 + eps):
            lam = (g[j] - n) / (n * (g[j] - 1.0))
            u *= 1.0 - lam
            u[j] += lam
        else:  # a support point is no longer needed: drop its weight (away step)
            k = S[int(np.argmin(g[S]))]
            mu = min((n - g[k]) / (n * (g[k] - 1.0)), u[k] / (1.0 - u[k]))
            u *= 1.0 + mu
            u[k] -= mu
            u[u < 1e-14] = 0.0
    raise RuntimeError(f"MVEE active-set polish did not reach eps={eps} in {max_outer} rounds")


def _extremal_init(P: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Initial weights on the 2d points extreme along the principal axes (Kumar & Yildirim 2005 start
    from such a core set): few points carry weight, so few away steps are needed to drop the rest."""
    idx = np.flatnonzero(valid)
    V = P[idx]
    _, _, Wt = np.linalg.svd(V - V.mean(axis=0), full_matrices=False)
    proj = V @ Wt.T
    core = np.unique(np.concatenate([np.argmax(proj, axis=0), np.argmin(proj, axis=0)]))
    u = np.zeros(len(P))
    u[idx[core]] = 1.0 / len(core)
    return u


def _exact(Q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    X = np.einsum("bm,bmi,bmj->bij", u, Q, Q)
    Xinv = np.linalg.inv(X)
    g = np.einsum("bmi,bij,bmj->bm", Q, Xinv, Q)
    return Xinv, g


def khachiyan_plain(points: np.ndarray, tol: float = 1e-7, max_iter: int = 200_000) -> Ellipsoid:
    """Khachiyan's original algorithm on all points, full recomputation per step (benchmark reference)."""
    P = _check_points(points)
    n_pts, d = P.shape
    n = d + 1
    Q = np.hstack([P, np.ones((n_pts, 1))])
    u = np.full(n_pts, 1.0 / n_pts)
    eps = tol * d / n
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is reported)
        X = (Q * u[:, None]).T @ Q
        g = np.einsum("ij,jk,ik->i", Q, np.linalg.inv(X), Q)
        j = int(np.argmax(g))
        if g[j] / n - 1.0 <= eps:
            break
        lam = (g[j] - n) / (n * (g[j] - 1.0))
        u *= 1.0 - lam
        u[j] += lam
    c = u @ P
    M = (P * u[:, None]).T @ P - np.outer(c, c)
    return Ellipsoid.from_shape(c, np.linalg.inv(M) / d, it, tol)


# ------------------------------------------------------------------------------------- planes
def plane_coordinates(points: np.ndarray, origin: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """2-D coordinates of 3-D points in the plane spanned by orthonormal ``e1``, ``e2`` through ``origin``."""
    d = np.asarray(points, float) - origin
    return np.stack([d @ e1, d @ e2], axis=-1)


# ------------------------------------------------------------------------------- similarity f1-f4
def center_distance(srl: Ellipsoid, ref: Ellipsoid) -> float:
    """f1, CD: |O2 - O1| (Huo eq. 12)."""
    return float(np.linalg.norm(ref.center - srl.center))


def semimajor_axis_distance(srl: Ellipsoid, ref: Ellipsoid) -> float:
    """f2, S-MAD: cosine distance of the semimajor axes, 1 - |cos angle| (Huo eq. 13).

    An axis direction has no sign, so the absolute cosine is used (flipping either axis leaves f2
    unchanged); eq. (13) as printed applies cos() to the cosine, read here as a typo.
    """
    c = abs(float(srl.major_axis @ ref.major_axis))
    return 1.0 - min(c, 1.0)


def oblateness_distance(srl: Ellipsoid, ref: Ellipsoid) -> float:
    """f3, |ln(Obl_2 / Obl_1)| (Huo eq. 14), oblateness floored at :data:`OBLATENESS_FLOOR`."""
    o1 = max(srl.oblateness, OBLATENESS_FLOOR)
    o2 = max(ref.oblateness, OBLATENESS_FLOOR)
    return abs(math.log(o2 / o1))


def volume_ratio(srl: Ellipsoid, ref: Ellipsoid) -> float:
    """f4, vol_ref / vol_SRL (Huo eq. 15): smaller when the SRL ellipsoid is larger."""
    return ref.volume / srl.volume


def similarity_indices(srl: Ellipsoid, ref: Ellipsoid) -> np.ndarray:
    """(f1, f2, f3, f4) of an SRL ellipsoid against a reference ellipsoid of the same dimension."""
    if srl.dim != ref.dim:
        raise ValueError(f"cannot compare a {srl.dim}-D ellipsoid with a {ref.dim}-D one")
    return np.array([
        center_distance(srl, ref), semimajor_axis_distance(srl, ref),
        oblateness_distance(srl, ref), volume_ratio(srl, ref),
    ])
