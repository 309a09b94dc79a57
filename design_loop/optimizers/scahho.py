"""Harris Hawks optimisation (HHO; Heidari et al. 2019, Liu et al. 2024 eqs. 21-33) and SCA-HHO of
Liu et al. (2024): Chebyshev chaotic initialisation (eq. 34, k = 3), a sine-cosine perturbation of the
whole flock after ``stagnation`` generations without improvement (eqs. 35-36, a = 2), and merit
retention of the perturbed hawks (eq. 37).

One iteration is up to three ask/tell rounds: (1) every hawk's move (exploration, eq. 22; hard or soft
besiege, eqs. 24-25; or the first dive candidate Y of eqs. 26/31); (2) the Levy dive candidate Z
(eqs. 27/32) for diving hawks whose Y did not improve; (3) SCA-HHO only, when stagnant: the sine-cosine
candidates X' (eq. 35), kept only if better (eq. 37).
Choices where the paper is silent (``docs/paper_mapping.md``): B_1 in eq. (22) is the lower bound lb
(Heidari's original); E_0 ~ U(-1, 1) per hawk and iteration, the jump strength J = 2 (1 - rand); the
perturbation is allowed at any t (the printed condition "t > T" can never hold) once the best cost
has not improved for ``stagnation`` generations; Chebyshev sequences start from x_0 ~ U(-1, 1) per
variable and hawk i takes the i-th iterate.
"""

from __future__ import annotations

import math

import numpy as np

from design_loop.optimizers.base import Optimizer, clip_to_bounds


# ------------------------------------------------------------------------------- pure functions
def chebyshev_init(n: int, xl: np.ndarray, xu: np.ndarray, rng: np.random.Generator, k: int = 3) -> np.ndarray:
    """Initial population from the Chebyshev map x_{m+1} = cos(k arccos x_m) on [-1, 1] (Liu eq. 34)."""
    x = rng.uniform(-1.0, 1.0, size=len(xl))
    out = np.empty((n, len(xl)))
    for i in range(n):
        x = np.cos(k * np.arccos(np.clip(x, -1.0, 1.0)))
        out[i] = x
    return xl + (out + 1.0) / 2.0 * (xu - xl)


def levy_flight(shape, rng: np.random.Generator, beta: float = 1.5) -> np.ndarray:
    """LF(D) = 0.01 u sigma / |v|^(1/beta) with sigma of Liu eq. (30) (Mantegna's algorithm, eq. 29)."""
    sigma = (math.gamma(1 + beta) * math.sin(math.pi * beta / 2)
             / (math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2))) ** (1 / beta)
    u = rng.normal(size=shape)
    v = rng.normal(size=shape)
    return 0.01 * u * sigma / np.abs(v) ** (1 / beta)


def hho_moves(
    X: np.ndarray, rabbit: np.ndarray, t: int, T: int, xl: np.ndarray, xu: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-round positions of every hawk (Liu eqs. 21-26, 31) and, for diving hawks, their Levy dive Z.

    Returns (Y, Z, dive) where dive[i] marks hawks whose move is greedy: Y is taken only if it improves,
    otherwise Z (eqs. 28, 33).
    """
    n, d = X.shape
    Xm = X.mean(axis=0)  # eq. (21)
    Y = np.empty_like(X)
    Z = np.full_like(X, np.nan)
    dive = np.zeros(n, dtype=bool)
    for i in range(n):
        E0 = rng.uniform(-1.0, 1.0)
        E = 2.0 * E0 * (1.0 - t / T)  # eq. (23)
        if abs(E) >= 1.0:  # exploration, eq. (22)
            q = rng.uniform()
            if q >= 0.5:
                Xr = X[rng.integers(n)]
                Y[i] = Xr - rng.uniform() * np.abs(Xr - 2.0 * rng.uniform() * X[i])
            else:
                Y[i] = (rabbit - Xm) - rng.uniform() * (xl + rng.uniform() * (xu - xl))
            continue
        r = rng.uniform()
        J = 2.0 * (1.0 - rng.uniform())
        if r >= 0.5 and abs(E) < 0.5:  # hard besiege, eq. (24)
            Y[i] = rabbit - E * np.abs(rabbit - X[i])
        elif r >= 0.5:  # soft besiege, eq. (25)
            Y[i] = (rabbit - X[i]) - E * np.abs(J * rabbit - X[i])
        else:
            dive[i] = True
            ref = Xm if abs(E) < 0.5 else X[i]  # hard (eq. 26) or soft (eq. 31) dive
            Y[i] = rabbit - E * np.abs(J * rabbit - ref)
            Z[i] = Y[i] + rng.uniform(size=d) * levy_flight(d, rng)  # eqs. (27), (32)
    return Y, Z, dive


def sine_cosine(X: np.ndarray, gbest: np.ndarray, t: int, T: int, rng: np.random.Generator, a: float = 2.0):
    """Sine-cosine candidates X' (Liu eq. 35) with r1 = a - t a / T (eq. 36)."""
    n, d = X.shape
    r1 = a - t * a / T
    r2 = rng.uniform(0.0, 2.0 * np.pi, size=(n, d))
    r3 = rng.uniform(0.0, 2.0, size=(n, d))
    r4 = rng.uniform(size=(n, d))
    trig = np.where(r4 <= 0.5, np.sin(r2), np.cos(r2))
    return X + r1 * trig * np.abs(r3 * gbest - X)


# ------------------------------------------------------------------------------------ optimisers
class HHO(Optimizer):
    """Harris Hawks optimisation (Heidari et al. 2019) as written in Liu et al. (2024) eqs. 21-33."""

    name = "hho"
    sca = False

    def __init__(self, n_var, xl, xu, pop_size: int = 100, rng=None, max_iter: int = 300, *, a: float = 2.0,
                 stagnation: int = 5, chebyshev_k: int = 3):
        super().__init__(n_var, xl, xu, pop_size, rng if rng is not None else np.random.default_rng(), max_iter)
        self.a, self.stagnation, self.k = float(a), int(stagnation), int(chebyshev_k)
        self.X = self.fX = None
        self.phase = "init"
        self._stall = 0
        self._last_best = np.inf

    def _initial(self) -> np.ndarray:
        return self.uniform(self.pop_size)

    def _ask(self) -> np.ndarray:
        if self.phase == "init":
            return self._initial()
        if self.phase == "move":
            rabbit = self.X[int(np.argmin(self.fX))]
            self.Y, self.Z, self.dive = hho_moves(self.X, rabbit, self.iteration, self.max_iter, self.xl, self.xu,
                                                  self.rng)
            self.Y = clip_to_bounds(self.Y, self.xl, self.xu)
            return self.Y
        if self.phase == "dive":
            return clip_to_bounds(self.Z[self.need_z], self.xl, self.xu)
        if self.phase == "sca":
            gbest = self.X[int(np.argmin(self.fX))]
            return sine_cosine(self.X, gbest, self.iteration, self.max_iter, self.rng, self.a)
        raise RuntimeError(f"unknown phase {self.phase}")

    def _tell(self, X, cost, F) -> bool:
        if self.phase == "init":
            self.X, self.fX = X.copy(), cost.copy()
            self.phase = "move"
            return True  # the initial population counts as iteration 0 -> 1
        if self.phase == "move":
            accept = ~self.dive | (cost < self.fX)  # non-greedy moves always; dives only if Y improves
            self.X[accept], self.fX[accept] = X[accept], cost[accept]
            self.need_z = self.dive & ~accept
            if self.need_z.any():
                self.phase = "dive"
                return False
            return self._end_of_move()
        if self.phase == "dive":
            idx = np.flatnonzero(self.need_z)
            better = cost < self.fX[idx]
            self.X[idx[better]], self.fX[idx[better]] = X[better], cost[better]
            return self._end_of_move()
        if self.phase == "sca":  # merit retention, eq. (37)
            better = cost < self.fX
            self.X[better], self.fX[better] = X[better], cost[better]
            self._stall = 0
            self.phase = "move"
            return True
        raise RuntimeError(f"unknown phase {self.phase}")

    def _end_of_move(self) -> bool:
        best = float(self.fX.min())
        self._stall = self._stall + 1 if best >= self._last_best else 0
        self._last_best = min(best, self._last_best)
        if self.sca and self._stall >= self.stagnation:
            self.phase = "sca"
            return False
        self.phase = "move"
        return True


class SCAHHO(HHO):
    """SCA-HHO of Liu et al. (2024): HHO + Chebyshev initialisation + sine-cosine perturbation + merit
    retention, with a = 2 and five stagnant generations as in the paper."""

    name = "scahho"
    sca = True

    def _initial(self) -> np.ndarray:
        return chebyshev_init(self.pop_size, self.xl, self.xu, self.rng, self.k)
