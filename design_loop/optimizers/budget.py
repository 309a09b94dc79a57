"""Equal evaluation budgets: any optimiser stops after exactly ``max_evals`` evaluations (pymoo's ``n_eval``
termination, without its overshoot of up to one generation).

Algorithms differ in evaluations per iteration (Harris Hawks' greedy dives and SCA-HHO's sine-cosine round ask for
more than ``pop_size`` points in some iterations; niapy's firefly moves and evaluates every firefly once per brighter
one), so comparing them at equal *iterations* gives some of them more evaluations. :class:`EvaluationBudget` wraps
an optimiser: its last round is cut to the remaining budget (the first points it asked for are evaluated, the
optimiser's state is not updated with a partial generation) and ``done()`` becomes true exactly at the budget.
Schedules that depend on the planned iterations (HHO's escape energy, PSO's inertia, MSCFA's noise decay) keep the
nominal ``max_iter``.
"""

from __future__ import annotations

import numpy as np

from design_loop.optimizers.base import Optimizer, OptimResult


class EvaluationBudget:
    """``inner`` stopped after exactly ``max_evals`` evaluations (same ask/tell/done/result API)."""

    def __init__(self, inner: Optimizer, max_evals: int):
        if int(max_evals) < 1:
            raise ValueError(f"max_evals must be >= 1, got {max_evals}")
        self.inner, self.max_evals = inner, int(max_evals)
        self.name = inner.name
        self._cut: int | None = None  # size of the truncated final round, while it is pending
        self._final: tuple[float, np.ndarray, np.ndarray | None] | None = None
        self._extra_evals = 0
        self._done_partial = False

    # -------------------------------------------------------------- delegated state
    def __getattr__(self, item):  # n_var, xl, xu, pop_size, max_iter, rng, labels, ...
        return getattr(self.inner, item)

    @property
    def n_evals(self) -> int:
        return self.inner.n_evals + self._extra_evals

    @property
    def iteration(self) -> int:
        return self.inner.iteration + int(self._done_partial)

    @property
    def f_best(self) -> float:
        if self._final is not None and self._final[0] < self.inner.f_best:
            return self._final[0]
        return self.inner.f_best

    @property
    def x_best(self):
        if self._final is not None and self._final[0] < self.inner.f_best:
            return self._final[1]
        return self.inner.x_best

    @property
    def history(self) -> list[float]:
        return self.inner.history + ([self.f_best] if self._done_partial else [])

    # -------------------------------------------------------------- loop
    def done(self, max_iter: int | None = None) -> bool:
        """True once ``max_evals`` evaluations are spent (``max_iter`` is ignored: the budget decides)."""
        return self.n_evals >= self.max_evals

    def ask(self) -> np.ndarray:
        if self.done():
            raise RuntimeError(f"{self.name}: the budget of {self.max_evals} evaluations is spent")
        X = self.inner.ask()
        left = self.max_evals - self.inner.n_evals
        if len(X) > left:
            self._cut = left
            return X[:left].copy()
        return X

    def tell(self, X: np.ndarray, cost: np.ndarray, F: np.ndarray | None = None) -> None:
        if self._cut is None:
            self.inner.tell(X, cost, F)
            return
        X = np.asarray(X, float)
        pending = self.inner._pending
        if pending is None or X.shape[0] != self._cut or not np.array_equal(X, pending[: self._cut]):
            raise ValueError(f"{self.name}: tell() must receive the points returned by ask()")
        cost = np.asarray(cost, float).reshape(-1)
        cost = np.where(np.isnan(cost), np.inf, cost)
        i = int(np.argmin(cost))
        F_i = None if F is None else np.asarray(F, float).reshape(len(X), -1)[i].copy()
        self._final = (float(cost[i]), X[i].copy(), F_i)
        self._extra_evals += len(X)
        self._done_partial = True
        self._cut = None
        self.inner._pending = None  # the optimiser's generation stays unfinished: the run is over

    def result(self) -> OptimResult:
        r = self.inner.result()
        if self._final is not None and self._final[0] < r.f_best:
            r.f_best, r.x_best, r.F_best = self._final[0], self._final[1].copy(), self._final[2]
        r.n_evals = self.n_evals
        r.n_iter = self.iteration
        r.history = self.history
        return r

    def close(self) -> None:
        if hasattr(self.inner, "close"):
            self.inner.close()
