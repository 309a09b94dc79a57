"""MSCFA behaviour (Huo et al. 2025, Algorithm 1, eqs. 19-27): each update law moves a firefly by exactly the
printed step, so a sign or scale error in eqs. (20), (22) or (25)-(27) fails here."""

import numpy as np
import pytest

from design_loop.optimizers import make_optimizer
from design_loop.optimizers.mscfa import attraction, mscfa_step, repulsion

LO, HI = np.zeros(2), np.full(2, 10.0)
PAPER = dict(I0=1.0, Imin=0.2, gamma=1.0, beta0=1.0, beta_min=0.01, eta=10.0, regen_scale=0.1, alpha_decay=0.98)


def step(X, cost, F=None, fractions=(1 / 3, 1 / 3, 1 / 3), alpha=0.0, seed=0, **kw):
    return mscfa_step(np.asarray(X, float), np.asarray(cost, float), F, LO, HI, 0, np.random.default_rng(seed),
                      alpha=alpha, fractions=fractions, **{**PAPER, **kw})


def test_attraction_moves_toward_the_brighter_firefly_by_eq20():
    """High-correlation law (25): x_i + I(r_ij) (x_j - x_i), r in the box scaled to [0, 1]^d (eq. 21)."""
    X = np.array([[2.0, 3.0], [6.0, 7.0]])
    s = step(X, [0.0, 1.0], fractions=(1, 0, 0))  # both in SubP_H; firefly 1 sees the brighter firefly 0
    r = np.linalg.norm((X[0] - X[1]) / (HI - LO))
    I = PAPER["I0"] * np.exp(-PAPER["gamma"] * r**2) + PAPER["Imin"]
    np.testing.assert_allclose(s.X[1], X[1] + I * (X[0] - X[1]), atol=1e-12)
    assert 0.2 < I < 1.2
    np.testing.assert_allclose(s.X[0], X[0])  # the best has nobody brighter and no noise (alpha = 0)
    assert np.linalg.norm(s.X[1] - X[0]) < np.linalg.norm(X[1] - X[0])  # closer to the brighter one
    assert not s.regenerated.any()


def test_repulsion_moves_away_from_the_repulsion_centre_by_eq22():
    """Low-correlation law (27): x_i - beta(r_ik) (x_k - x_i); on a scalar cost the centres are the
    low-correlation fireflies (never the firefly itself)."""
    X = np.array([[5.0, 5.0], [5.5, 5.0]])
    s = step(X, [0.0, 1.0], fractions=(0, 0, 1))
    r = 0.5 / 10.0
    beta = PAPER["beta0"] * np.exp(-PAPER["eta"] * r**2) + PAPER["beta_min"]
    np.testing.assert_allclose(s.X[1], X[1] - beta * (X[0] - X[1]), atol=1e-12)
    np.testing.assert_allclose(s.X[0], X[0] - beta * (X[1] - X[0]), atol=1e-12)
    assert np.linalg.norm(s.X[1] - s.X[0]) > np.linalg.norm(X[1] - X[0])  # they move apart


def test_medium_law_combines_both_eq26():
    X = np.array([[1.0, 1.0], [4.0, 2.0], [8.0, 9.0]])
    cost = [0.0, 1.0, 2.0]
    s = step(X, cost, fractions=(0, 1, 0))  # all three in SubP_M
    # firefly 2: attracted by a random brighter one (0 or 1), repelled by its nearest centre (no low group, so the
    # worst firefly: itself excluded -> none) -> pure attraction toward 0 or 1
    moved = s.X[2] - X[2]
    options = []
    for j in (0, 1):
        r = np.linalg.norm((X[j] - X[2]) / 10.0)
        options.append(attraction(r, 1.0, 0.2, 1.0) * (X[j] - X[2]))
    assert min(np.abs(moved - o).max() for o in options) < 1e-12


@pytest.mark.parametrize("sign,scale", [(-1, 1), (1, 5)])
def test_a_wrong_sign_or_scale_is_visible(sign, scale):
    """What the tests above guard against: a reversed or x5 step ends elsewhere than the printed law."""
    X = np.array([[2.0, 3.0], [6.0, 7.0]])
    s = step(X, [0.0, 1.0], fractions=(1, 0, 0))
    r = np.linalg.norm((X[0] - X[1]) / 10.0)
    wrong = X[1] + sign * scale * attraction(r, 1.0, 0.2, 1.0) * (X[0] - X[1])
    assert np.abs(s.X[1] - wrong).max() > 0.5
    beta = repulsion(np.array(0.05), 1.0, 0.01, 10.0)
    assert beta == pytest.approx(np.exp(-10 * 0.05**2) + 0.01)


def test_regeneration_only_with_two_or_more_objectives():
    """Definition 1 / eq. (19): on a scalar cost nothing is dominated (the old code regenerated 80 of 81); with
    objective vectors exactly the dominated fireflies are regenerated near a dominator."""
    rng = np.random.default_rng(3)
    X = rng.uniform(LO, HI, (81, 2))
    cost = rng.uniform(size=81)
    s = step(X, cost, alpha=0.5)
    assert s.regenerated.sum() == 0
    F = np.column_stack([cost, rng.uniform(size=81)])  # 2 objectives: dominated = worse in both and in cost
    s2 = step(X, cost, F)
    dominated = np.array([np.any((cost < cost[b]) & np.all(F <= F[b], axis=1) & np.any(F < F[b], axis=1))
                          for b in range(81)])
    np.testing.assert_array_equal(s2.regenerated, dominated)
    assert 0 < dominated.sum() < 81
    for y in np.flatnonzero(dominated):  # within k/2 = 0.05 (UB - LB) of some dominator
        dom = np.flatnonzero((cost < cost[y]) & np.all(F <= F[y], axis=1) & np.any(F < F[y], axis=1))
        assert np.min(np.abs(s2.X[y] - X[dom]).max(axis=1)) <= 0.05 * 10.0 + 1e-12


def test_scalar_run_updates_by_the_laws_not_by_regeneration():
    """A whole scalar MSCFA run: no regeneration in any iteration, and far better than random search with the
    same 3,000 evaluations."""
    runs = {}
    for name in ("mscfa", "random"):
        opt = make_optimizer(name, 3, -5.12, 5.12, 30, np.random.default_rng(0), 100)
        for _ in range(100):
            X = opt.ask()
            opt.tell(X, np.sum((X - 0.3) ** 2, axis=1))
        runs[name] = opt
    assert runs["mscfa"].regenerated_per_iteration == [0] * 100
    assert runs["mscfa"].n_evals == runs["random"].n_evals == 3000
    assert runs["mscfa"].result().f_best < 0.1 * runs["random"].result().f_best
