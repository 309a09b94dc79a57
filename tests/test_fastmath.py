"""srl_gym.fastmath: the env step's small-array helpers give numpy's own results bit for bit."""

import numpy as np

from srl_gym.fastmath import clip, norm


def test_norm_is_numpys_norm_bit_for_bit():
    rng = np.random.default_rng(3)
    for n in (1, 3, 6, 17):
        for _ in range(200):
            x = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 4)
            assert norm(x) == float(np.linalg.norm(x))
    assert np.isnan(norm(np.array([1.0, np.nan]))) and norm(np.array([np.inf, 1.0])) == np.inf


def test_clip_is_numpys_clip_bit_for_bit():
    rng = np.random.default_rng(4)
    x = rng.standard_normal(50) * 3
    lo, hi = -rng.random(50), rng.random(50)
    assert np.array_equal(clip(x, lo, hi), np.clip(x, lo, hi))
    assert np.array_equal(clip(x, -0.5, 0.5), np.clip(x, -0.5, 0.5))
    assert np.isnan(clip(np.array([np.nan]), 0.0, 1.0)[0])
