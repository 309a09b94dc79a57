"""Random search: ``pop_size`` uniform points per iteration (the floor every optimiser must beat)."""

from __future__ import annotations

import numpy as np

from design_loop.optimizers.base import Optimizer


class RandomSearch(Optimizer):
    name = "random"

    def _ask(self) -> np.ndarray:
        return self.uniform(self.pop_size)

    def _tell(self, X, cost, F) -> bool:
        return True
