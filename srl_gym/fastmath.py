"""Small-array helpers for the env step's hot path (issue 17's speed item)."""

from __future__ import annotations

import math

import numpy as np


def clip(x, lo, hi):
    """``np.clip(x, lo, hi)`` without its dispatch overhead (about 3 us per call on the few-element arrays and
    scalars of an env step): numpy defines clip as exactly ``minimum(maximum(x, lo), hi)``, NaN propagated."""
    return np.minimum(np.maximum(x, lo), hi)


def norm(x: np.ndarray) -> float:
    """``float(np.linalg.norm(x))`` of a 1-D float array, bit for bit (numpy computes ``sqrt(x.dot(x))`` for it too),
    without its dispatch (a few us per call on the env step's 3-vectors)."""
    return math.sqrt(x.dot(x))
