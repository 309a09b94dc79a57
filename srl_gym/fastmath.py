"""Small-array helpers for the env step's hot path (issue 17's speed item)."""

from __future__ import annotations

import numpy as np


def clip(x, lo, hi):
    """``np.clip(x, lo, hi)`` without its dispatch overhead (about 3 us per call on the few-element arrays and
    scalars of an env step): numpy defines clip as exactly ``minimum(maximum(x, lo), hi)``, NaN propagated."""
    return np.minimum(np.maximum(x, lo), hi)
