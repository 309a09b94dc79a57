"""Agreement between a static design ranking and a learned one: rank correlations with bootstrap confidence
intervals, ties, top-k overlap, regret, Pareto front. Higher is better for both inputs (pass -Phi, not Phi).

Bootstrap: designs are resampled in pairs and the same statistic (scipy's Spearman rho / Kendall tau-b) is
computed on every resample. A resample with a constant side has no ranking to correlate: it counts as no
association (0) instead of being dropped, since dropping it keeps only the resamples that contain the few designs
that differ and gives intervals that can exclude the estimate (8 designs, 7 tied: tau +0.50, CI [+0.51, +0.83]).
An interval that still does not contain the estimate, or one with too few distinct values to resample, is not
reported (``ci_note`` says why).
"""

from __future__ import annotations

import numpy as np
from scipy import stats

#: A score is *nearly constant* when one value is shared by at least this share of the designs, or its range is
#: below ``CONSTANT_RTOL`` of its magnitude: its rank statistics, top-k overlap and regret are then not informative.
MAX_TIE_SHARE = 0.75
CONSTANT_RTOL = 1e-9


def _corr(kind: str, a: np.ndarray, b: np.ndarray) -> float:
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")  # undefined for a constant ranking
    fn = stats.spearmanr if kind == "spearman" else stats.kendalltau
    return float(fn(a, b)[0])


def ties(v) -> dict:
    """Ties of one score over the designs: ``n_tied`` designs share their value with another one; the largest
    group of equal values has ``largest_group`` designs (value ``largest_value``)."""
    v = np.asarray(v, float)
    if not len(v):
        return {"n": 0, "n_distinct": 0, "n_tied": 0, "largest_group": 0, "largest_value": None}
    vals, counts = np.unique(v, return_counts=True)
    i = int(np.argmax(counts))
    return {"n": len(v), "n_distinct": len(vals), "n_tied": int(counts[counts > 1].sum()),
            "largest_group": int(counts[i]), "largest_value": float(vals[i])}


def nearly_constant(v, max_tie_share: float = MAX_TIE_SHARE, rtol: float = CONSTANT_RTOL) -> bool:
    """True when one value is shared by >= ``max_tie_share`` of the designs or the range is negligible."""
    v = np.asarray(v, float)
    if len(v) < 2:
        return True
    t = ties(v)
    scale = max(1.0, float(np.max(np.abs(v))))
    return t["largest_group"] >= max_tie_share * len(v) or float(np.ptp(v)) <= rtol * scale


def rank_correlation(a, b, kind: str = "spearman", n_boot: int = 2000, level: float = 0.95, seed: int = 0) -> dict:
    """Spearman rho or Kendall tau-b of (a, b) with a percentile bootstrap CI over designs (resampled in pairs).

    Resamples with a constant side count as 0 (``n_undefined`` says how many). NaN when undefined (fewer than
    3 designs or a constant input); the CI is NaN, with ``ci_note``, when it would not contain the estimate."""
    if kind not in ("spearman", "kendall"):
        raise ValueError(f"kind must be 'spearman' or 'kendall', got {kind!r}")
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"need two 1-D arrays of equal length, got {a.shape} and {b.shape}")
    n = len(a)
    out = {"kind": kind, "n": n, "value": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"),
           "level": level, "n_boot": n_boot, "n_valid": 0, "n_undefined": 0, "ci_note": ""}
    if n < 3:
        out["ci_note"] = f"{n} designs: too few"
        return out
    out["value"] = _corr(kind, a, b)
    if not np.isfinite(out["value"]):
        out["ci_note"] = "a constant side"
        return out
    rng = np.random.default_rng(seed)
    boots = np.empty(n_boot)
    n_undef = 0
    for i in range(n_boot):
        idx = rng.integers(0, n, n)
        v = _corr(kind, a[idx], b[idx])
        if not np.isfinite(v):
            n_undef += 1
            v = 0.0
        boots[i] = v
    out["n_valid"], out["n_undefined"] = n_boot - n_undef, n_undef
    lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2])
    if lo <= out["value"] <= hi:
        out["ci_low"], out["ci_high"] = float(lo), float(hi)
    else:
        out["ci_note"] = (f"the bootstrap interval [{lo:+.2f}, {hi:+.2f}] does not contain the estimate (too few "
                          f"distinct values to resample)")
    if n_undef:
        note = f"{100 * n_undef / n_boot:.0f} % of resamples had a constant side (counted as 0)"
        out["ci_note"] = f"{out['ci_note']}; {note}" if out["ci_note"] else note
    return out


def top_k_chance(b, k: int) -> float:
    """Expected :func:`top_k_overlap` of k designs picked at random: the share of designs that count as top-k of
    ``b`` (ties with its k-th best value included). 1.0 means any pick overlaps fully: the overlap says nothing."""
    b = np.asarray(b, float)
    k = int(min(k, len(b)))
    if k < 1:
        return float("nan")
    kth = np.sort(b)[::-1][k - 1]
    return float(np.mean(b >= kth))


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
