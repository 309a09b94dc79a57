"""Agreement between a static design ranking and a learned one: rank correlations with bootstrap confidence
intervals, top-k overlap, regret, Pareto front. Higher is better for both inputs (pass -Phi, not Phi)."""

from __future__ import annotations

import numpy as np
from scipy import stats


def _corr(kind: str, a: np.ndarray, b: np.ndarray) -> float:
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")  # undefined for a constant ranking
    fn = stats.spearmanr if kind == "spearman" else stats.kendalltau
    return float(fn(a, b)[0])


def rank_correlation(a, b, kind: str = "spearman", n_boot: int = 2000, level: float = 0.95, seed: int = 0) -> dict:
    """Spearman rho or Kendall tau-b of (a, b) with a percentile bootstrap CI over designs (resampled in pairs).

    Resamples with a constant side are skipped; ``n_valid`` says how many were used. NaN when undefined (fewer than
    3 designs or a constant input)."""
    if kind not in ("spearman", "kendall"):
        raise ValueError(f"kind must be 'spearman' or 'kendall', got {kind!r}")
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"need two 1-D arrays of equal length, got {a.shape} and {b.shape}")
    n = len(a)
    out = {"kind": kind, "n": n, "value": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"),
           "level": level, "n_boot": n_boot, "n_valid": 0}
    if n < 3:
        return out
    out["value"] = _corr(kind, a, b)
    rng = np.random.default_rng(seed)
    boots = []
    for _ in range(n_boot):
        idx = rng.integers(0, n, n)
        v = _corr(kind, a[idx], b[idx])
        if np.isfinite(v):
            boots.append(v)
    out["n_valid"] = len(boots)
    if boots:
        lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2])
        out["ci_low"], out["ci_high"] = float(lo), float(hi)
    return out


def top_k_overlap(a, b, k: int) -> float:
    """Fraction of the top-k by ``a`` that are in the top-k by ``b``; designs tied with b's k-th best value count as
    top-k of b (a success rate has many ties), a's ties are broken by index. NaN when a side is constant."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    k = int(min(k, len(a)))
    if k < 1 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    ta = np.argsort(-a, kind="stable")[:k]
    kth = np.sort(b)[::-1][k - 1]
    return float(np.mean(b[ta] >= kth))


def regret(static_goodness, learned) -> dict:
    """Learned performance lost by choosing the static optimum: max(learned) - learned[argmax(static)]."""
    s, y = np.asarray(static_goodness, float), np.asarray(learned, float)
    i_s, i_y = int(np.argmax(s)), int(np.argmax(y))
    r = float(y[i_y] - y[i_s])
    span = float(np.ptp(y))
    return {"regret": r, "regret_fraction_of_range": r / span if span > 0 else 0.0, "static_best_index": i_s,
            "learned_best_index": i_y, "learned_at_static_best": float(y[i_s]), "learned_best": float(y[i_y])}


def pareto_front(F) -> np.ndarray:
    """Indices of the non-dominated rows of F (all objectives minimised), sorted by the first objective."""
    F = np.asarray(F, float)
    le = np.all(F[:, None, :] <= F[None, :, :], axis=-1)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=-1)
    dominated = np.any(le & lt, axis=0)
    idx = np.flatnonzero(~dominated)
    return idx[np.argsort(F[idx, 0], kind="stable")]
