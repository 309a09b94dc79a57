"""MSCFA, the multi-subpopulation correction firefly algorithm of Huo et al. (2025), Algorithm 1.

Each iteration (Algorithm 1, lines 3-11): evaluate; rank the fireflies by the correlation
psi = |Phi(x_i) - Phi(x_b)| (eq. 24); replace every Pareto-dominated firefly (Definition 1) by a new
one near its dominator (eq. 19), its old position becoming a repulsion centre (eq. 22); split the
population into high / medium / low correlation subpopulations and move them by eqs. (25) / (26) / (27)
with the attraction of eq. (20).

Choices where the paper is silent (``docs/paper_mapping.md``; all are constructor arguments):
- initial population (eq. 23): a random subset of a jittered uniform grid (``init="grid"``);
- distances r (eq. 21) in the box normalised to [0, 1]^d, so gamma and eta do not depend on units;
- dominator of a dominated firefly: a random one among those dominating it; k of eq. (19) =
  ``regen_scale`` x (UB - LB);
- x_j (brighter firefly) for eqs. (25)-(26): a random firefly with lower Phi (the best one moves
  only by its noise); x_k (repulsion centre) for eqs. (26)-(27): the nearest repulsion centre of this
  iteration, or the worst firefly when nothing was dominated;
- subpopulation sizes: ``fractions`` (default thirds) of the ranking by psi;
- noise eps_i = alpha_t (rand - 0.5) (UB - LB) with alpha_t = alpha * alpha_decay^t (Yang's firefly
  algorithm), alpha = 0.5 as in the paper.
"""

from __future__ import annotations

import numpy as np

from design_loop.optimizers.base import Optimizer


# ------------------------------------------------------------------------------- pure functions
def grid_init(n: int, xl: np.ndarray, xu: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Uniform initial population (Huo eq. 23): k levels per variable (k^d >= n), a random subset of
    the grid cells, a uniform point inside each chosen cell."""
    d = len(xl)
    k = 1
    while k**d < n:
        k += 1
    cells = rng.choice(k**d, size=n, replace=False)
    idx = np.stack(np.unravel_index(cells, (k,) * d), axis=-1)
    u = (idx + rng.uniform(size=(n, d))) / k
    return xl + u * (xu - xl)


def attraction(r: np.ndarray, I0: float, Imin: float, gamma: float) -> np.ndarray:
    """I(r) = I0 exp(-gamma r^2) + Imin (Huo eq. 20)."""
    return I0 * np.exp(-gamma * r**2) + Imin


def repulsion(r: np.ndarray, beta0: float, beta_min: float, eta: float) -> np.ndarray:
    """beta(r) = beta0 exp(-eta r^2) + beta_min (Huo eq. 22)."""
    return beta0 * np.exp(-eta * r**2) + beta_min


def dominance_matrix(cost: np.ndarray, F: np.ndarray) -> np.ndarray:
    """D[a, b] = True when a Pareto-dominates b (Huo Definition 1): Phi(a) < Phi(b), f_i(a) <= f_i(b)
    for every objective and f_i(a) < f_i(b) for at least one."""
    le = np.all(F[:, None, :] <= F[None, :, :], axis=-1)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=-1)
    return (cost[:, None] < cost[None, :]) & le & lt


def mscfa_step(
    X: np.ndarray, cost: np.ndarray, F: np.ndarray, xl: np.ndarray, xu: np.ndarray, t: int,
    rng: np.random.Generator, *, I0: float, Imin: float, gamma: float, beta0: float, beta_min: float,
    eta: float, alpha: float, alpha_decay: float, regen_scale: float, fractions: tuple[float, float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """One MSCFA iteration (Algorithm 1, lines 6-11). Returns the new positions and the subpopulation
    label of every firefly (0 = high, 1 = medium, 2 = low correlation)."""
    n, d = X.shape
    span = xu - xl
    U = (X - xl) / span
    best = int(np.argmin(cost))
    psi = np.abs(cost - cost[best])  # eq. (24)
    order = np.argsort(psi, kind="stable")
    # Pareto dominance (Definition 1) and regeneration near a dominator (eq. 19)
    D = dominance_matrix(cost, F)
    dominated = np.flatnonzero(D.any(axis=0))
    Xn = X.copy()
    repulsors = X[dominated].copy()
    for y in dominated:
        x = int(rng.choice(np.flatnonzero(D[:, y])))
        Xn[y] = X[x] + regen_scale * span * (rng.uniform(size=d) - 0.5)
    if len(repulsors) == 0:
        repulsors = X[[int(np.argmax(cost))]]
    Ur = (repulsors - xl) / span
    # subpopulations by correlation rank
    c = np.cumsum(np.asarray(fractions) / np.sum(fractions))
    cut = np.round(c * n).astype(int)
    label = np.empty(n, dtype=int)
    label[order[: cut[0]]] = 0
    label[order[cut[0] : cut[1]]] = 1
    label[order[cut[1] :]] = 2
    alpha_t = alpha * alpha_decay**t
    regenerated = np.zeros(n, dtype=bool)
    regenerated[dominated] = True
    for i in range(n):
        if regenerated[i]:
            continue
        eps = alpha_t * (rng.uniform(size=d) - 0.5) * span
        brighter = np.flatnonzero(cost < cost[i])
        step = np.zeros(d)
        if label[i] in (0, 1) and brighter.size:
            j = int(rng.choice(brighter))
            r_ij = np.linalg.norm(U[j] - U[i])
            step += attraction(r_ij, I0, Imin, gamma) * (X[j] - X[i])  # eqs. (25), (26)
        if label[i] in (1, 2):
            dist = np.linalg.norm(Ur - U[i], axis=1)
            k = int(np.argmin(dist))
            step -= repulsion(dist[k], beta0, beta_min, eta) * (repulsors[k] - X[i])  # eqs. (26), (27)
        Xn[i] = X[i] + step + eps
    return Xn, label


# ------------------------------------------------------------------------------------ optimiser
class MSCFA(Optimizer):
    """Huo et al. (2025) Algorithm 1 with the paper's defaults (Pop = 81, MaxDT = 300, alpha = 0.5,
    I0 = 1, Imin = 0.2, gamma = 1, beta0 = 1, beta_min = 0.01, eta = 10).

    ``tell`` accepts the objective vectors F for the dominance check; without them, the cost alone is
    used (then every firefly is dominated by every better one).
    """

    name = "mscfa"

    def __init__(self, n_var, xl, xu, pop_size: int = 81, rng=None, max_iter: int = 300, *, I0: float = 1.0,
                 Imin: float = 0.2, gamma: float = 1.0, beta0: float = 1.0, beta_min: float = 0.01,
                 eta: float = 10.0, alpha: float = 0.5, alpha_decay: float = 0.98, regen_scale: float = 0.1,
                 fractions: tuple[float, float, float] = (1 / 3, 1 / 3, 1 / 3), init: str = "grid"):
        super().__init__(n_var, xl, xu, pop_size, rng if rng is not None else np.random.default_rng(), max_iter)
        if init not in ("grid", "uniform"):
            raise ValueError(f"init must be 'grid' or 'uniform', got {init!r}")
        if len(fractions) != 3 or min(fractions) < 0 or sum(fractions) <= 0:
            raise ValueError(f"fractions must be three non-negative numbers, got {fractions!r}")
        self.params = dict(I0=I0, Imin=Imin, gamma=gamma, beta0=beta0, beta_min=beta_min, eta=eta, alpha=alpha,
                           alpha_decay=alpha_decay, regen_scale=regen_scale, fractions=tuple(fractions))
        self.init = init
        self.X: np.ndarray | None = None
        self.labels: np.ndarray | None = None

    def _ask(self) -> np.ndarray:
        if self.X is None:
            self.X = (grid_init(self.pop_size, self.xl, self.xu, self.rng) if self.init == "grid"
                      else self.uniform(self.pop_size))
        return self.X

    def _tell(self, X, cost, F) -> bool:
        Fd = cost[:, None] if F is None else F
        Xn, self.labels = mscfa_step(X, cost, Fd, self.xl, self.xu, self.iteration, self.rng, **self.params)
        self.X = Xn
        return True
