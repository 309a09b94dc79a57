"""Agreement statistics of the bi-level report: known answers and invariants."""

import numpy as np
import pytest

from design_loop.rank_stats import pareto_front, rank_correlation, regret, top_k_overlap


def test_rank_correlations_known_answers():
    a, b = [1.0, 2.0, 3.0], [1.0, 3.0, 2.0]
    assert rank_correlation(a, b, "spearman", n_boot=10)["value"] == pytest.approx(0.5)  # 1 - 6*2/(3*8)
    assert rank_correlation(a, b, "kendall", n_boot=10)["value"] == pytest.approx(1 / 3)  # (2 - 1) / 3 pairs
    x = np.arange(10.0)
    assert rank_correlation(x, x**3, n_boot=10)["value"] == pytest.approx(1.0)  # any increasing map
    assert rank_correlation(x, -x, "kendall", n_boot=10)["value"] == pytest.approx(-1.0)


def test_bootstrap_interval_is_seeded_bounded_and_brackets_the_estimate():
    rng = np.random.default_rng(1)
    a = rng.normal(size=40)
    b = a + rng.normal(size=40)
    r1, r2 = rank_correlation(a, b, n_boot=500, seed=3), rank_correlation(a, b, n_boot=500, seed=3)
    assert r1 == r2
    assert -1 <= r1["ci_low"] <= r1["value"] <= r1["ci_high"] <= 1 and r1["n_valid"] == 500
    assert r1["ci_low"] > 0  # a clear positive association is significant at n = 40


def test_constant_or_tiny_inputs_are_undefined_not_zero():
    assert np.isnan(rank_correlation([1, 2, 3, 4], [0, 0, 0, 0], n_boot=10)["value"])
    assert np.isnan(rank_correlation([1, 2], [1, 2], n_boot=10)["value"])
    assert np.isnan(top_k_overlap([1, 2, 3], [0, 0, 0], 2))
    with pytest.raises(ValueError, match="equal length"):
        rank_correlation([1, 2, 3], [1, 2], n_boot=10)
    with pytest.raises(ValueError, match="spearman"):
        rank_correlation([1, 2, 3], [1, 2, 3], "pearson")


def test_top_k_overlap_regret_and_pareto_known_answers():
    static = np.array([5.0, 4.0, 3.0, 2.0, 1.0])  # higher is better
    learned = np.array([1.0, 9.0, 3.0, 4.0, 0.0])
    assert top_k_overlap(static, learned, 2) == 0.5  # {0, 1} vs {1, 3}
    assert top_k_overlap(static, [1.0, 0.0, 1.0, 1.0, 0.0], 2) == 0.5  # ties: {0, 2, 3} all count as top-2
    r = regret(static, learned)
    assert r["regret"] == 8.0 and r["static_best_index"] == 0 and r["learned_best_index"] == 1
    assert r["regret_fraction_of_range"] == pytest.approx(8 / 9)
    F = np.array([[1.0, 5.0], [2.0, 2.0], [3.0, 3.0], [4.0, 1.0], [2.0, 2.0]])
    assert pareto_front(F).tolist() == [0, 1, 4, 3]  # [3, 3] is dominated by [2, 2]; duplicates both stay
