"""Polynomial muscle paths: muscle lengths as polynomials of the joint coordinates, fitted to a MuJoCo model's
exact wrapping geometry (the approach of OpenSim's ``PolynomialPathFitter``, OpenSim 4.5, and of Sobinov et al.
2020, "Approximating complex musculoskeletal biomechanics using multidimensional autogenerating polynomials").

Each muscle's length L(x) is a polynomial of total degree <= ``degree`` in the normalised coordinates it crosses
(x = (q - centre) / half-width over the fitted box); its moment arms are the polynomial's exact derivatives, so
lengths and moment arms stay consistent (r = -dL/dq everywhere). The fit is a linear least squares over sampled
postures on the lengths and their derivatives together (the exact model gives both), and its error is measured on
postures it was not fitted to (:attr:`PolynomialPaths.error`).

Coordinates come in independent ``blocks`` (the two legs): a muscle's polynomial uses the coordinates of one block
only, and a muscle crossing coordinates of two blocks is an error. Evaluation costs one small power table and one
matrix-vector product per block, instead of MuJoCo's kinematics and tendon wrapping.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np

#: |dL/dq| [m/rad] above which a muscle counts as crossing a coordinate (at one of the fitted postures)
CROSSING_TOL = 1e-4


def monomial_exponents(n_vars: int, degree: int) -> np.ndarray:
    """All exponent vectors (P, n_vars) of total degree <= ``degree``, the constant first, by degree."""
    ex = [e for e in itertools.product(range(degree + 1), repeat=n_vars) if sum(e) <= degree]
    return np.array(sorted(ex, key=lambda e: (sum(e), tuple(-v for v in e))), dtype=int).reshape(-1, n_vars)


def monomials(x: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Values (..., P) of the monomials x^E at points x (..., n_vars)."""
    d = int(E.max()) if E.size else 0
    Xp = x[..., :, None] ** np.arange(d + 1)  # (..., n_vars, d + 1)
    return np.take_along_axis(Xp, np.broadcast_to(E.T, x.shape[:-1] + E.T.shape), axis=-1).prod(axis=-2)


def derivative_maps(E: np.ndarray) -> np.ndarray:
    """T (n_vars, P, P) with d/dx_j x^E_k = (T_j @ monomials(x, E))_k: E_kj times the monomial E_k - e_j (which is
    in the basis, being of lower degree)."""
    index = {tuple(e): k for k, e in enumerate(E)}
    n, P = E.shape[1], len(E)
    T = np.zeros((n, P, P))
    for k, e in enumerate(E):
        for j in range(n):
            if e[j] > 0:
                lower = list(e)
                lower[j] -= 1
                T[j, k, index[tuple(lower)]] = e[j]
    return T


class _Block:
    """The muscles of one coordinate block and their stacked coefficients: rows [L; dL/dq_1; ...; dL/dq_J]."""

    def __init__(self, cols: np.ndarray, muscles: np.ndarray, E: np.ndarray, K: np.ndarray):
        self.cols, self.muscles, self.E, self.K = cols, muscles, E, K
        self.n = len(muscles)
        self.ET = E.T.copy()
        self.powers = np.arange(int(E.max()) + 1)
        # flat positions of x_j^E_kj in the (J_b, degree + 1) power table, row j for coordinate j
        self.flat = (np.arange(len(cols))[:, None] * len(self.powers) + self.ET).ravel()
        self.shape = self.ET.shape
        # where the block's rows go: slices when its muscles and coordinates are contiguous (the legs: right, left)
        self.m_at = _as_slice(muscles)
        self.g_at = (_as_slice(cols), self.m_at)
        if not (isinstance(self.m_at, slice) and isinstance(self.g_at[0], slice)):
            self.g_at = np.ix_(cols, muscles)


def _as_slice(idx: np.ndarray):
    """idx as a slice if it is a contiguous ascending range (assignment through a slice is the cheap one)."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


class PolynomialPaths:
    """Fitted muscle-length polynomials over a box of coordinates.

    ``exact(q) -> (L (N,), dL/dq (N, J))``: the exact geometry at coordinates q (J,) inside the box ``[lo, hi]``;
    ``blocks``: index lists partitioning range(J). Fitted on ``n_fit`` postures drawn uniformly in the box from
    ``seed`` (same seed, same coefficients), errors measured on ``n_test`` further postures.
    """

    def __init__(self, exact: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], lo, hi,
                 blocks: Sequence[Sequence[int]], *, degree: int = 6, n_fit: int = 2500, n_test: int = 500,
                 seed: int = 0):
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        if lo.shape != hi.shape or lo.ndim != 1 or not np.all(hi > lo):
            raise ValueError(f"the box needs lo < hi per coordinate, got lo={lo.tolist()}, hi={hi.tolist()}")
        J = len(lo)
        if sorted(i for b in blocks for i in b) != list(range(J)):
            raise ValueError(f"blocks {blocks} must partition the {J} coordinates")
        if not 1 <= degree <= 10:
            raise ValueError(f"degree = {degree} is outside [1, 10]")
        self.lo, self.hi, self.degree = lo, hi, int(degree)
        self.centre, self.half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        self._inv_half = 1.0 / self.half
        rng = np.random.default_rng(seed)
        Q = self._postures(rng, n_fit, blocks)
        L, G = self._sample(exact, Q)
        N = L.shape[1]
        self.n_muscles = N
        crossing = np.abs(G).max(axis=0) > CROSSING_TOL  # (N, J)
        self.blocks: list[_Block] = []
        X = (Q - self.centre) / self.half
        owner = np.full(N, -1)
        for bi, cols in enumerate(blocks):
            cols = np.array(cols, dtype=int)
            inside = crossing[:, cols].any(axis=1)
            outside = crossing[:, np.setdiff1d(np.arange(J), cols)].any(axis=1)
            both = np.flatnonzero(inside & outside)
            if len(both):
                raise ValueError(f"muscle {int(both[0])} crosses coordinates of two blocks")
            owner[inside] = bi
        owner[owner < 0] = 0  # a muscle crossing nothing (constant length) goes to the first block
        for bi, cols in enumerate(blocks):
            cols = np.array(cols, dtype=int)
            mus = np.flatnonzero(owner == bi)
            E = monomial_exponents(len(cols), degree)
            T = derivative_maps(E)
            Phi = monomials(X[:, cols], E)  # (n, P)
            dPhi = np.stack([Phi @ T[j].T for j in range(len(cols))], axis=1)  # (n, J_b, P): d monomial / dx_j
            C = np.zeros((len(mus), len(E)))
            masks: dict[tuple, list[int]] = {}
            for r, m in enumerate(mus):
                masks.setdefault(tuple(crossing[m, cols]), []).append(r)
            for mask, rows in masks.items():
                mk = np.array(mask, dtype=bool)
                allowed = np.all((E == 0) | mk[None, :], axis=1)  # monomials of the crossed coordinates only
                sel = mus[rows]
                A = np.concatenate([Phi[:, allowed], dPhi[:, mk][:, :, allowed].reshape(-1, allowed.sum())])
                dX = G[:, sel][:, :, cols[mk]] * self.half[cols[mk]]  # dL/dx = dL/dq * half-width
                B = np.concatenate([L[:, sel], dX.transpose(0, 2, 1).reshape(-1, len(sel))])
                scale = np.maximum(np.abs(A).max(axis=0), 1e-300)  # column scaling for the conditioning
                sol = np.linalg.lstsq(A / scale, B, rcond=None)[0] / scale[:, None]
                C[np.ix_(rows, np.flatnonzero(allowed))] = sol.T
            K = np.concatenate([C] + [(C @ T[j]) / self.half[c] for j, c in enumerate(cols)])
            self.blocks.append(_Block(cols, mus, E, K))
        Qt = self._postures(rng, n_test, blocks)
        Lt, Gt = self._sample(exact, Qt)
        out = [self.evaluate(q) for q in Qt]
        eL = np.abs(np.array([o[0] for o in out]) - Lt)
        eG = np.abs(np.array([o[1] for o in out]) - Gt)
        #: errors on the test postures [mm]: moment arm RMS, 99th percentile and maximum over every muscle and
        #: coordinate, and the largest length error
        self.error = {"moment_arm_rms_mm": float(np.sqrt(np.mean(eG ** 2)) * 1e3),
                      "moment_arm_p99_mm": float(np.percentile(eG, 99) * 1e3),
                      "moment_arm_max_mm": float(eG.max() * 1e3), "length_max_mm": float(eL.max() * 1e3)}

    def _postures(self, rng: np.random.Generator, n: int, blocks) -> np.ndarray:
        """n postures uniform in the box; blocks with the same box get the same values (the two legs: a left-right
        symmetric model then gives mirror-image polynomials, as its exact geometry is)."""
        Q = self.lo + rng.uniform(size=(n, len(self.lo))) * (self.hi - self.lo)
        first: dict[bytes, list[int]] = {}
        for cols in blocks:
            key = self.lo[list(cols)].tobytes() + self.hi[list(cols)].tobytes()
            if key in first:
                Q[:, list(cols)] = Q[:, first[key]]
            else:
                first[key] = list(cols)
        return Q

    @staticmethod
    def _sample(exact, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = [exact(q) for q in Q]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(L (N,), dL/dq (N, J)) at coordinates q (J,), each clamped into the box (beyond it, the value and the
        derivative at its face: the exact model's clamped coordinates behave alike). dL/dq is the transposed view
        of a (J, N) array."""
        x = (np.minimum(np.maximum(q, self.lo), self.hi) - self.centre) * self._inv_half
        L = np.empty(self.n_muscles)
        GT = np.zeros((len(q), self.n_muscles))
        for b in self.blocks:
            out = b.K @ (x[b.cols][:, None] ** b.powers).take(b.flat).reshape(b.shape).prod(axis=0)
            L[b.m_at] = out[: b.n]
            GT[b.g_at] = out[b.n :].reshape(-1, b.n)
        return L, GT.T
