"""Cost functions the study runner optimises: one interface over the design problems and test functions.

``objective(X) -> (cost, F, status)``: cost (n,) to minimise, objective vectors F (n, m) or None, and a
status string per point ("ok" or "failed: <reason>"; a failed point costs +inf and the study goes on).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Objective:
    name: str
    n_var: int
    xl: np.ndarray
    xu: np.ndarray
    n_obj: int
    fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]]
    describe: Callable[[np.ndarray], dict] | None = None  # extra numbers for result tables
    info: dict = field(default_factory=dict)

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, list[str]]:
        X = np.atleast_2d(X)
        try:
            cost, F = self.fn(X)
            return np.asarray(cost, float), None if F is None else np.asarray(F, float), ["ok"] * len(X)
        except Exception:  # isolate the failing points; the others keep their values
            if len(X) == 1:
                raise
        cost = np.full(len(X), np.inf)
        F = None if self.n_obj == 1 else np.full((len(X), self.n_obj), np.inf)
        status = []
        for i in range(len(X)):
            try:
                c, f = self.fn(X[i : i + 1])
                cost[i] = c[0]
                if F is not None and f is not None:
                    F[i] = f[0]
                status.append("ok")
            except Exception as exc:  # noqa: BLE001 - recorded in the store, the loop continues
                status.append(f"failed: {type(exc).__name__}: {exc}"[:500])
        return cost, F, status


def huo2025(config: str = "huo2025") -> Objective:
    """Phi of Huo et al. (2025) with the 11 objectives as F (SRLDesignProblem)."""
    from design_loop.problems.srl_huo2025 import SRLDesignProblem

    prob = SRLDesignProblem(config)

    def fn(X):
        ev = prob.evaluate(X)
        return ev.phi, ev.F

    def describe(x):
        return {"total_length": float(np.sum(x[:4]))}

    return Objective("srl_huo2025", 5, prob.xl.copy(), prob.xu.copy(), prob.n_obj, fn, describe)


def liu2024(weights=(0.6, 0.4), enforce_length: bool = False, shoulder_width: float = 500.0) -> Objective:
    """-Z of Liu et al. (2024) eq. (15); F = (-2[S(A1)+S(A2)], S(A3)) for multi-objective optimisers."""
    from design_loop.problems.exo_liu2024 import ExoWorkspaceProblem

    prob = ExoWorkspaceProblem(tuple(weights), shoulder_width, enforce_length)

    def fn(X):
        ev = prob.evaluate(X)
        return ev.cost, ev.F

    def describe(x):
        ev = prob.evaluate(x[None])
        a = ev.areas
        return {"objective_value": float(ev.Z[0]), "S_A1": float(a.S_A1[0]), "S_A2": float(a.S_A2[0]),
                "S_A3": float(a.S_A3[0]), "workspace_area": float(a.workspace_area[0]),
                "satisfies_length_constraint": bool(ev.satisfies_length_constraint[0]),
                "total_length": float(np.sum(x))}

    return Objective("exo_liu2024", 3, prob.xl.copy(), prob.xu.copy(), 2, fn, describe)


def sphere(n_var: int = 5, shift: float = 0.3, delay_s: float = 0.0) -> Objective:
    """sum (x - shift)^2 on [-5.12, 5.12]^n (optimum 0 away from the centre of the box).

    ``delay_s`` sleeps per call to stand in for an expensive simulation (resume tests, benchmarks).
    """
    def fn(X):
        if delay_s:
            time.sleep(delay_s)
        return np.sum((X - shift) ** 2, axis=1), None

    return Objective("sphere", int(n_var), np.full(int(n_var), -5.12), np.full(int(n_var), 5.12), 1, fn)


def rastrigin(n_var: int = 5, shift: float = 0.3) -> Objective:
    n_var = int(n_var)
    """Shifted Rastrigin on [-5.12, 5.12]^n, optimum 0 at x = shift."""
    def fn(X):
        Y = X - shift
        return 10.0 * n_var + np.sum(Y**2 - 10.0 * np.cos(2 * np.pi * Y), axis=1), None

    return Objective("rastrigin", n_var, np.full(n_var, -5.12), np.full(n_var, 5.12), 1, fn)


PROBLEMS = {"srl_huo2025": huo2025, "exo_liu2024": liu2024, "sphere": sphere, "rastrigin": rastrigin}
