"""Thin ask/tell adapters around established libraries, so baselines are trusted implementations.

- :class:`PymooNSGA2`: pymoo's NSGA-II on the problem's objective vectors F (all 11 of Huo eq. 4); the
  base class reports the member with the best scalar cost (Phi).
- :class:`PymooPSO`: pymoo's PSO with Liu et al. (2024) §4 settings: c1 = c2 = 1.5, |v| <= 3 (problem
  units), inertia w decreasing linearly 0.8 -> 0.4, no fuzzy adaptation and no perturbation of the best.
- :class:`NiapyFirefly`: niapy's plain firefly algorithm. niapy drives its own loop and evaluates one
  point at a time, so it runs in a worker thread and every evaluation becomes an ask/tell of one point.

The injected ``np.random.Generator`` is the library's random state (pymoo) or seeds it (niapy).
"""

from __future__ import annotations

import queue
import threading

import numpy as np

from design_loop.optimizers.base import Optimizer


class _PymooAdapter(Optimizer):
    def __init__(self, n_var, xl, xu, pop_size, rng, max_iter, n_obj: int):
        super().__init__(n_var, xl, xu, pop_size, rng if rng is not None else np.random.default_rng(), max_iter)
        from pymoo.core.problem import Problem

        self.n_obj = int(n_obj)
        self._problem = Problem(n_var=self.n_var, n_obj=self.n_obj, xl=self.xl, xu=self.xu)
        self.algorithm = self._make()
        self.algorithm.setup(self._problem, termination=("n_gen", max_iter + 1), seed=0, verbose=False)
        self.algorithm.random_state = self.rng  # the injected generator drives every random draw
        self._infills = None

    def _ask(self) -> np.ndarray:
        self._before_ask()
        self._infills = self.algorithm.ask()
        return self._infills.get("X")

    def _tell(self, X, cost, F) -> bool:
        objectives = self._objectives(cost, F)
        self._infills.set("F", objectives)
        self.algorithm.tell(infills=self._infills)
        return True

    def _objectives(self, cost, F):
        if self.n_obj == 1:
            return cost[:, None]
        if F is None or F.shape[1] != self.n_obj:
            got = None if F is None else F.shape
            raise ValueError(f"{self.name} needs {self.n_obj} objectives per point, got {got}")
        return np.where(np.isfinite(F), F, 1e300)

    def _before_ask(self) -> None:
        pass


class PymooNSGA2(_PymooAdapter):
    name = "nsga2"

    def __init__(self, n_var, xl, xu, pop_size: int = 81, rng=None, max_iter: int = 300, *, n_obj: int = 1):
        super().__init__(n_var, xl, xu, pop_size, rng, max_iter, n_obj)

    def _make(self):
        from pymoo.algorithms.moo.nsga2 import NSGA2

        return NSGA2(pop_size=self.pop_size, eliminate_duplicates=True)


class PymooPSO(_PymooAdapter):
    name = "pso"

    def __init__(self, n_var, xl, xu, pop_size: int = 100, rng=None, max_iter: int = 300, *, c1: float = 1.5,
                 c2: float = 1.5, w_max: float = 0.8, w_min: float = 0.4, v_max: float = 3.0, n_obj: int = 1):
        self.c1, self.c2, self.w_max, self.w_min, self.v_max = c1, c2, w_max, w_min, v_max
        super().__init__(n_var, xl, xu, pop_size, rng, max_iter, 1)

    def _make(self):
        from pymoo.algorithms.soo.nonconvex.pso import PSO

        return PSO(pop_size=self.pop_size, w=self.w_max, c1=self.c1, c2=self.c2, adaptive=False,
                   pertube_best=False, initial_velocity="zero")

    def _before_ask(self) -> None:
        alg = self.algorithm
        alg.V_max = np.full(self.n_var, float(self.v_max))
        alg.w = self.w_max - (self.w_max - self.w_min) * min(self.iteration, self.max_iter) / self.max_iter


class NiapyFirefly(Optimizer):
    """niapy's FireflyAlgorithm (Yang 2008) through a worker thread; one ask/tell per evaluation.

    Parameters default to niapy's own (alpha = 1, beta0 = 1, gamma = 0.01, theta = 0.97).

    An iteration is one niapy generation (``pop_size`` evaluations after the initial population).
    """

    name = "firefly"

    def __init__(self, n_var, xl, xu, pop_size: int = 81, rng=None, max_iter: int = 300, *, alpha: float = 1.0,
                 beta0: float = 1.0, gamma: float = 0.01, theta: float = 0.97):
        super().__init__(n_var, xl, xu, pop_size, rng if rng is not None else np.random.default_rng(), max_iter)
        self.params = dict(alpha=alpha, beta0=beta0, gamma=gamma, theta=theta)
        self._seed = int(self.rng.integers(2**31))
        self._to_opt: queue.Queue = queue.Queue()
        self._to_lib: queue.Queue = queue.Queue()
        self._thread: threading.Thread | None = None
        self._evals_in_iter = 0

    def _worker(self) -> None:
        from niapy.algorithms.basic import FireflyAlgorithm
        from niapy.problems import Problem
        from niapy.task import Task

        outer = self

        class _Callback(Problem):
            def __init__(self):
                super().__init__(dimension=outer.n_var, lower=outer.xl, upper=outer.xu)

            def _evaluate(self, x):
                outer._to_opt.put(np.array(x, dtype=float))
                value = outer._to_lib.get()
                if value is None:
                    raise SystemExit  # the optimiser was closed
                return value

        algo = FireflyAlgorithm(population_size=self.pop_size, seed=self._seed, **self.params)
        task = Task(problem=_Callback(), max_iters=self.max_iter + 1)
        try:
            algo.run(task)
        except SystemExit:
            return
        self._to_opt.put(None)

    def _ask(self) -> np.ndarray:
        if self._thread is None:
            self._thread = threading.Thread(target=self._worker, daemon=True)
            self._thread.start()
        x = self._to_opt.get()
        if x is None:
            raise RuntimeError("niapy finished its iterations; stop asking")
        return x[None]

    def _tell(self, X, cost, F) -> bool:
        self._to_lib.put(float(cost[0]))
        self._evals_in_iter += 1
        if self._evals_in_iter >= self.pop_size:
            self._evals_in_iter = 0
            return True
        return False

    def close(self) -> None:
        if self._thread is not None and self._thread.is_alive():
            self._to_lib.put(None)
