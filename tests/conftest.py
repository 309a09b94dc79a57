"""Shared test helpers."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from srl_gym.design import DESIGN_LB, DESIGN_UB


def random_designs(rng: np.random.Generator, n: int) -> np.ndarray:
    """n design vectors uniformly inside the Huo eq. (3) bounds, shape (n, 5)."""
    return rng.uniform(DESIGN_LB, DESIGN_UB, size=(n, 5))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
