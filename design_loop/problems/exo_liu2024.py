"""Upper-limb exoskeleton workspace problem of Liu et al. (2024): x = (H2, L2, L3) in mm.

Kinematics: the end point of eq. (4) from the MDH model of Table 1 (Monte-Carlo workspace of §2.2.1).
Objective: max Z = 2 w1 [S(A1) + S(A2)] - w2 S(A3) (eq. 15) with the areas of eqs. (8)-(14) and the
shoulder width S = 500 mm; bounds (16)-(18); the total-length constraint (20) H2 + L2 + L3 <= 800 mm is
optional (``enforce_length``), and every evaluation reports whether it holds. The paper's own optimum
(200, 400, 400) mm violates (20) (sum 1000 mm), which is why the switch exists.
As a minimisation problem the cost is -Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

XL = np.array([0.0, 0.0, 0.0])
XU = np.array([200.0, 400.0, 400.0])  # eqs. (16)-(18)
MAX_TOTAL_LENGTH = 800.0  # eq. (20)
JOINT_RANGES_DEG = ((-90.0, 90.0), (-90.0, 90.0), (0.0, 180.0))  # §2.2.1, eq. (19)


def end_point(H2, L2, L3, theta: np.ndarray) -> np.ndarray:
    """End point p = (px, py, pz) of Liu eq. (4) for joint angles theta (..., 3) [rad] -> (..., 3) [mm]."""
    t1, t2 = theta[..., 0], theta[..., 1]
    px = H2 * np.cos(t1) * np.cos(t2) - L3 * np.sin(t1) - L2 * np.sin(t1)
    py = L2 * np.cos(t1) + L3 * np.cos(t1) + H2 * np.cos(t2) * np.sin(t1)
    pz = -H2 * np.sin(t2)
    return np.stack([px, py, pz], axis=-1)


def workspace_points(x, n: int = 20_000, rng: np.random.Generator | None = None) -> np.ndarray:
    """Monte-Carlo workspace (§2.2.1: N = 20,000 samples of the joint ranges), shape (n, 3) [mm]."""
    rng = rng if rng is not None else np.random.default_rng(0)
    lo, hi = np.deg2rad(np.array(JOINT_RANGES_DEG)).T
    theta = rng.uniform(lo, hi, size=(n, 3))
    return end_point(*np.asarray(x, float), theta)


@dataclass(frozen=True)
class Areas:
    """Eqs. (8)-(14), vectorised over a population."""

    R: np.ndarray
    r: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    S_A1: np.ndarray
    S_A2: np.ndarray
    S_A3: np.ndarray

    @property
    def workspace_area(self) -> np.ndarray:
        """f1 = 2 [S(A1) + S(A2)] (eq. 6): the projected workspace of both arms [mm^2]."""
        return 2.0 * (self.S_A1 + self.S_A2)


def areas(X: np.ndarray, S: float = 500.0) -> Areas:
    """Workspace-projection areas of Liu eqs. (8)-(14) for X (n, 3) = (H2, L2, L3) [mm].

    Where the printed formulas are undefined we take their limits: H2 / sqrt(L2^2 + H2^2) = 0 when
    H2 = L2 = 0, and the overlap S(A3) = 0 when the two arms cannot meet (2R <= S) or the formula turns
    negative.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    H2, L2, L3 = X[:, 0], X[:, 1], X[:, 2]
    R = np.sqrt(H2**2 + (L2 + L3) ** 2)  # eq. (8)
    r = np.sqrt(H2**2 + L2**2)  # eq. (9)
    beta = np.arctan2(H2, L2 + L3)  # eq. (10)
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma = np.arccos(np.clip(S / (2.0 * R), -1.0, 1.0))  # eq. (11)
        sin_ratio = np.where(r > 0, H2 / np.where(r > 0, r, 1.0), 0.0)
    S_A2 = np.pi * (R - r) ** 2 / 4.0  # eq. (13)
    S_A1 = (np.pi * (R**2 - r**2) - S_A2 - L3 * (R - r) * sin_ratio) / 2.0  # eq. (12)
    S_A3 = (2.0 * R - S) * (R * np.sin(gamma) - R * np.sin(beta)) / 2.0  # eq. (14)
    S_A3 = np.where(2.0 * R > S, np.maximum(S_A3, 0.0), 0.0)
    return Areas(R, r, beta, gamma, S_A1, S_A2, S_A3)


@dataclass(frozen=True)
class ExoEvaluation:
    X: np.ndarray
    Z: np.ndarray  # eq. (15), to maximise
    cost: np.ndarray  # -Z (+ penalty when the length constraint is enforced and violated)
    F: np.ndarray  # (n, 2): (-f1, f2) for multi-objective optimisers (both minimised)
    areas: Areas
    satisfies_length_constraint: np.ndarray


class ExoWorkspaceProblem:
    """Liu et al. (2024) workspace model with weights (w1, w2), w1 + w2 = 1."""

    n_var = 3
    n_obj = 2
    var_names = ("H2", "L2", "L3")
    xl = XL
    xu = XU

    def __init__(self, weights: tuple[float, float] = (0.6, 0.4), shoulder_width: float = 500.0,
                 enforce_length: bool = False, penalty: float = 1e4):
        w1, w2 = (float(w) for w in weights)
        if min(w1, w2) < 0 or abs(w1 + w2 - 1.0) > 1e-9:
            raise ValueError(f"weights must be non-negative and sum to 1 (eq. 15), got {weights!r}")
        if shoulder_width <= 0:
            raise ValueError(f"shoulder_width must be positive, got {shoulder_width}")
        self.weights = (w1, w2)
        self.S = float(shoulder_width)
        self.enforce_length = bool(enforce_length)
        self.penalty = float(penalty)

    def evaluate(self, X: np.ndarray) -> ExoEvaluation:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != 3 or not np.isfinite(X).all():
            raise ValueError(f"X must be finite with shape (n, 3) = (H2, L2, L3) in mm, got {X.shape}")
        if ((X < XL - 1e-9) | (X > XU + 1e-9)).any():
            i, j = map(int, np.argwhere((X < XL - 1e-9) | (X > XU + 1e-9))[0])
            raise ValueError(f"{self.var_names[j]} = {X[i, j]} mm is outside [{XL[j]}, {XU[j]}] mm (eqs. 16-18)")
        a = areas(X, self.S)
        w1, w2 = self.weights
        Z = 2.0 * w1 * (a.S_A1 + a.S_A2) - w2 * a.S_A3  # eq. (15)
        total = X.sum(axis=1)
        ok = total <= MAX_TOTAL_LENGTH + 1e-9
        cost = -Z
        if self.enforce_length:
            cost = cost + np.where(ok, 0.0, self.penalty * (total - MAX_TOTAL_LENGTH) + 1e6)
        return ExoEvaluation(X, Z, cost, np.stack([-a.workspace_area, a.S_A3], axis=-1), a, ok)
