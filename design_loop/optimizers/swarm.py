"""WOA and AOA, written here because neither pymoo nor niapy has them (DESIGN.md dependency notes).

- WOA: S. Mirjalili and A. Lewis, "The Whale Optimization Algorithm", Adv. Eng. Softw. 95:51-67, 2016,
  eqs. (2.1)-(2.8): a decreases linearly 2 -> 0, A = 2 a r1 - a, C = 2 r2 (scalars per whale, as in the
  authors' reference code), encircling / random search when |A| >= 1 / spiral with b = 1.
- AOA: L. Abualigah et al., "The Arithmetic Optimization Algorithm", Comput. Methods Appl. Mech. Eng.
  376:113609, 2021, eqs. (1)-(4): MOA(t) = Min + t (Max - Min) / T, MOP(t) = 1 - t^(1/alpha) / T^(1/alpha);
  division/multiplication explore, subtraction/addition exploit, greedy replacement of each solution.
  Liu et al. (2024) §4: MOA in [0.2, 1] ("MOP_Min/Max"), mu = 0.499, alpha = 5.
"""

from __future__ import annotations

import numpy as np

from design_loop.optimizers.base import Optimizer


def woa_step(X: np.ndarray, best: np.ndarray, t: int, T: int, rng: np.random.Generator, b: float = 1.0) -> np.ndarray:
    """New whale positions (Mirjalili & Lewis 2016, eqs. 2.1-2.8)."""
    n, d = X.shape
    a = 2.0 - 2.0 * t / T
    out = np.empty_like(X)
    for i in range(n):
        A = 2.0 * a * rng.uniform() - a
        C = 2.0 * rng.uniform()
        p = rng.uniform()
        l = rng.uniform(-1.0, 1.0)  # noqa: E741
        if p < 0.5:
            ref = best if abs(A) < 1.0 else X[rng.integers(n)]
            out[i] = ref - A * np.abs(C * ref - X[i])
        else:
            out[i] = np.abs(best - X[i]) * np.exp(b * l) * np.cos(2.0 * np.pi * l) + best
    return out


def aoa_step(best: np.ndarray, n: int, t: int, T: int, xl: np.ndarray, xu: np.ndarray, rng: np.random.Generator,
             moa_min: float = 0.2, moa_max: float = 1.0, mu: float = 0.499, alpha: float = 5.0) -> np.ndarray:
    """Candidate solutions of one AOA iteration (Abualigah et al. 2021, eqs. 1-4), shape (n, d)."""
    d = len(xl)
    moa = moa_min + t * (moa_max - moa_min) / T
    mop = 1.0 - (t ** (1.0 / alpha)) / (T ** (1.0 / alpha))
    eps = np.finfo(float).eps
    scale = (xu - xl) * mu + xl
    r1, r2, r3 = (rng.uniform(size=(n, d)) for _ in range(3))
    explore = r1 > moa
    div = best / (mop + eps) * scale
    mul = best * mop * scale
    sub = best - mop * scale
    add = best + mop * scale
    return np.where(explore, np.where(r2 > 0.5, div, mul), np.where(r3 > 0.5, sub, add))


class WOA(Optimizer):
    name = "woa"

    def __init__(self, n_var, xl, xu, pop_size: int = 100, rng=None, max_iter: int = 300, *, b: float = 1.0):
        super().__init__(n_var, xl, xu, pop_size, rng if rng is not None else np.random.default_rng(), max_iter)
        self.b = float(b)
        self.X = None

    def _ask(self) -> np.ndarray:
        if self.X is None:
            return self.uniform(self.pop_size)
        return woa_step(self.X, self.x_best, self.iteration, self.max_iter, self.rng, self.b)

    def _tell(self, X, cost, F) -> bool:
        self.X = X.copy()
        return True


class AOA(Optimizer):
    name = "aoa"

    def __init__(self, n_var, xl, xu, pop_size: int = 100, rng=None, max_iter: int = 300, *, moa_min: float = 0.2,
                 moa_max: float = 1.0, mu: float = 0.499, alpha: float = 5.0):
        super().__init__(n_var, xl, xu, pop_size, rng if rng is not None else np.random.default_rng(), max_iter)
        self.params = dict(moa_min=moa_min, moa_max=moa_max, mu=mu, alpha=alpha)
        self.X = self.fX = None

    def _ask(self) -> np.ndarray:
        if self.X is None:
            return self.uniform(self.pop_size)
        return aoa_step(self.x_best, self.pop_size, self.iteration, self.max_iter, self.xl, self.xu, self.rng,
                        **self.params)

    def _tell(self, X, cost, F) -> bool:
        if self.X is None:
            self.X, self.fX = X.copy(), cost.copy()
        else:
            better = cost < self.fX
            self.X[better], self.fX[better] = X[better], cost[better]
        return True
