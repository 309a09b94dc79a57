"""Optimiser API: problems evaluate, optimisers propose (DESIGN.md decision 6).

Every optimiser minimises a scalar cost with the pymoo-style ask/tell loop::

    opt = make_optimizer("mscfa", n_var=5, xl=LB, xu=UB, pop_size=81, rng=np.random.default_rng(0))
    while not opt.done(max_iter):
        X = opt.ask()                      # (n, n_var), always inside [xl, xu]
        cost, F = evaluate(X)              # cost (n,), optional objectives F (n, m)
        opt.tell(X, cost, F)
    res = opt.result()                     # best x, best cost, per-iteration history

An *iteration* is one generation of the algorithm; it may need more than one ask/tell round (e.g.
the greedy dives of Harris Hawks). Randomness comes only from the injected ``np.random.Generator``, so
the same seed gives the same history. The update rules of each algorithm are module-level pure
functions of (state, rng) so they can be tested on their own.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np


@dataclass
class OptimResult:
    """Best point found, its cost, and the best-so-far cost after every completed iteration."""

    x_best: np.ndarray
    f_best: float
    history: list[float] = field(default_factory=list)
    n_evals: int = 0
    n_iter: int = 0
    F_best: np.ndarray | None = None  # objectives of the best point, when the problem has them


def check_bounds(xl, xu, n_var: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounds as float arrays of length ``n_var``; diagnoses swapped or non-finite bounds."""
    lo = np.broadcast_to(np.asarray(xl, dtype=float), (n_var,)).copy()
    hi = np.broadcast_to(np.asarray(xu, dtype=float), (n_var,)).copy()
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise ValueError(f"bounds must be finite, got xl={lo.tolist()}, xu={hi.tolist()}")
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"xl[{i}] = {lo[i]} is not below xu[{i}] = {hi[i]} (did you swap the bounds?)")
    return lo, hi


def clip_to_bounds(X: np.ndarray, xl: np.ndarray, xu: np.ndarray) -> np.ndarray:
    """Bounds handling shared by all optimisers: project onto the box (NaN -> the box centre)."""
    X = np.where(np.isfinite(X), X, 0.5 * (xl + xu))
    return np.clip(X, xl, xu)


class Optimizer(ABC):
    """Base class: bookkeeping of the best point, history and evaluation count."""

    name: str = "optimizer"

    def __init__(self, n_var: int, xl, xu, pop_size: int, rng: np.random.Generator, max_iter: int = 300):
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        if int(pop_size) < 2:
            raise ValueError(f"pop_size must be >= 2, got {pop_size}")
        self.n_var = int(n_var)
        self.xl, self.xu = check_bounds(xl, xu, self.n_var)
        self.pop_size = int(pop_size)
        self.max_iter = int(max_iter)  # planned iterations (schedules such as HHO's escape energy use it)
        self.rng = rng
        self.iteration = 0  # completed iterations
        self.n_evals = 0
        self.x_best = None
        self.f_best = np.inf
        self.F_best = None
        self.history: list[float] = []
        self._pending: np.ndarray | None = None

    # ------------------------------------------------------------------ public loop
    def ask(self) -> np.ndarray:
        """Points to evaluate next, shape (n, n_var), inside the bounds."""
        if self._pending is not None:
            raise RuntimeError(f"{self.name}: ask() called twice without tell()")
        X = clip_to_bounds(np.asarray(self._ask(), dtype=float), self.xl, self.xu)
        self._pending = X
        return X.copy()

    def tell(self, X: np.ndarray, cost: np.ndarray, F: np.ndarray | None = None) -> None:
        """Costs (n,) (lower is better) and, optionally, objective vectors F (n, m) of the asked points."""
        if self._pending is None:
            raise RuntimeError(f"{self.name}: tell() called without ask()")
        X = np.asarray(X, dtype=float)
        if X.shape != self._pending.shape or not np.array_equal(X, self._pending):
            raise ValueError(f"{self.name}: tell() must receive the points returned by ask()")
        cost = np.asarray(cost, dtype=float).reshape(-1)
        if cost.shape[0] != X.shape[0]:
            raise ValueError(f"{self.name}: got {cost.shape[0]} costs for {X.shape[0]} points")
        cost = np.where(np.isnan(cost), np.inf, cost)  # a failed evaluation is the worst cost
        if F is not None:
            F = np.asarray(F, dtype=float).reshape(X.shape[0], -1)
        self._pending = None
        self.n_evals += X.shape[0]
        i = int(np.argmin(cost))
        if cost[i] < self.f_best:
            self.f_best = float(cost[i])
            self.x_best = X[i].copy()
            self.F_best = None if F is None else F[i].copy()
        if self._tell(X, cost, F):
            self.iteration += 1
            self.history.append(self.f_best)

    def done(self, max_iter: int) -> bool:
        return self.iteration >= max_iter

    def result(self) -> OptimResult:
        return OptimResult(
            None if self.x_best is None else self.x_best.copy(), self.f_best, list(self.history), self.n_evals,
            self.iteration, None if self.F_best is None else self.F_best.copy(),
        )

    # ------------------------------------------------------------------ to implement
    @abstractmethod
    def _ask(self) -> np.ndarray: ...

    @abstractmethod
    def _tell(self, X: np.ndarray, cost: np.ndarray, F: np.ndarray | None) -> bool:
        """Update the state; return True when this tell completed an iteration."""

    # ------------------------------------------------------------------ helpers
    def uniform(self, n: int) -> np.ndarray:
        return self.rng.uniform(self.xl, self.xu, size=(n, self.n_var))

    def normalize(self, X: np.ndarray) -> np.ndarray:
        return (X - self.xl) / (self.xu - self.xl)
