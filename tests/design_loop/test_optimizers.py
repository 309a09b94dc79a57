"""Optimisers: determinism, bounds, better than random search, paper-specific pieces."""

import numpy as np
import pytest

from design_loop.optimizers import OPTIMIZERS, make_optimizer
from design_loop.optimizers.mscfa import attraction, dominance_matrix, grid_init, repulsion
from design_loop.optimizers.scahho import chebyshev_init, levy_flight, sine_cosine
from design_loop.problems.objectives import rastrigin, sphere

FAST = [n for n in OPTIMIZERS if n != "firefly"]  # niapy's firefly evaluates one point per round


def _run(name, objective, seed, budget=2000, pop=20, max_iter=100):
    kw = {"n_obj": 1} if name == "nsga2" else {}
    opt = make_optimizer(name, objective.n_var, objective.xl, objective.xu, pop, np.random.default_rng(seed),
                         max_iter, **kw)
    asked = []
    while opt.n_evals < budget and not opt.done(max_iter):
        X = opt.ask()
        asked.append(X)
        cost, F, _ = objective(X)
        opt.tell(X, cost, F)
    if hasattr(opt, "close"):
        opt.close()
    return opt.result(), np.concatenate(asked)


@pytest.mark.parametrize("name", list(OPTIMIZERS))
def test_determinism_and_bounds(name):
    obj = sphere(4)
    budget = 300 if name == "firefly" else 600
    a, Xa = _run(name, obj, seed=7, budget=budget)
    b, Xb = _run(name, obj, seed=7, budget=budget)
    c, Xc = _run(name, obj, seed=8, budget=budget)
    assert a.history == b.history and np.array_equal(Xa, Xb)
    assert not np.array_equal(Xa[: len(Xc)], Xc[: len(Xa)])
    for X in (Xa, Xc):
        assert (X >= obj.xl).all() and (X <= obj.xu).all()
    assert np.all(np.diff(a.history) <= 0)  # best-so-far never rises


@pytest.mark.parametrize("name", ["mscfa", "scahho"])
@pytest.mark.parametrize("make", [sphere, rastrigin])
def test_beats_random_search_at_equal_evaluations(name, make):
    obj = make(5)
    wins = 0
    for seed in range(5):
        ours, _ = _run(name, obj, seed, budget=3000, pop=30)
        rand, _ = _run("random", obj, seed, budget=ours.n_evals, pop=30)
        wins += ours.f_best < rand.f_best
    assert wins >= 4


def test_bad_arguments():
    with pytest.raises(ValueError, match="did you swap the bounds"):
        make_optimizer("mscfa", 2, [1, 0], [0, 1], 10, np.random.default_rng(0))
    with pytest.raises(ValueError, match="did you mean 'mscfa'"):
        make_optimizer("mscf", 2, 0, 1, 10, np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        make_optimizer("woa", 2, 0, 1, 10, 42)
    opt = make_optimizer("random", 2, 0, 1, 4, np.random.default_rng(0))
    X = opt.ask()
    with pytest.raises(ValueError, match="points returned by ask"):
        opt.tell(X + 0.1, np.zeros(4))
    with pytest.raises(RuntimeError, match="without ask"):
        make_optimizer("random", 2, 0, 1, 4, np.random.default_rng(0)).tell(X, np.zeros(4))


def test_mscfa_pieces():
    rng = np.random.default_rng(0)
    lo, hi = np.zeros(5), np.ones(5)
    X = grid_init(81, lo, hi, rng)
    cells = np.floor(X * 3).astype(int)  # 3 levels per variable: 81 distinct cells of the 3^5 grid
    assert len({tuple(c) for c in cells}) == 81
    assert attraction(np.array(0.0), 1.0, 0.2, 1.0) == pytest.approx(1.2)  # eq. (20) at r = 0
    assert repulsion(np.array(10.0), 1.0, 0.01, 10.0) == pytest.approx(0.01)  # eq. (22) far away
    cost = np.array([1.0, 2.0, 3.0])
    F = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 2.0]])
    D = dominance_matrix(cost, F)
    assert D[0, 1] and D[0, 2] and not D[1, 2] and not D.diagonal().any()


def test_scahho_pieces():
    rng = np.random.default_rng(0)
    X = chebyshev_init(100, np.zeros(3), np.full(3, 2.0), rng)
    assert X.shape == (100, 3) and (X >= 0).all() and (X <= 2).all()
    # consecutive rows follow x_{n+1} = cos(3 arccos x_n) in [-1, 1] coordinates
    u = X - 1.0
    np.testing.assert_allclose(u[1:], np.cos(3 * np.arccos(u[:-1])), atol=1e-9)
    lf = levy_flight((20000,), rng)
    assert np.median(np.abs(lf)) < 0.02 and np.abs(lf).max() > 0.1  # heavy-tailed small steps
    Xs = sine_cosine(np.zeros((5, 2)), np.ones(2), t=300, T=300, rng=rng)
    np.testing.assert_allclose(Xs, 0.0)  # r1 = a - t a / T = 0 at the end


# ----------------------------------------------------------------------------- equal evaluation budgets
from design_loop.optimizers import EvaluationBudget  # noqa: E402


@pytest.mark.parametrize("name", list(OPTIMIZERS))
def test_every_optimizer_stops_at_exactly_the_budget(name):
    """SCA-HHO/HHO ask for more than pop points in some iterations and niapy's firefly evaluates point by point;
    with a budget every algorithm gets exactly max_evals evaluations, and the best of the cut last round counts."""
    obj = sphere(4)
    kw = {"n_obj": 1} if name == "nsga2" else {}
    opt = make_optimizer(name, obj.n_var, obj.xl, obj.xu, 10, np.random.default_rng(0), 30, max_evals=157, **kw)
    assert isinstance(opt, EvaluationBudget)
    seen = []
    while not opt.done():
        X = opt.ask()
        c, F, _ = obj(X)
        seen.append(c)
        opt.tell(X, c, F)
    opt.close()
    allc = np.concatenate(seen)
    res = opt.result()
    assert res.n_evals == opt.n_evals == len(allc) == 157
    assert res.f_best == allc.min()
    assert res.history[-1] == res.f_best and np.all(np.diff(res.history) <= 0)
    with pytest.raises(RuntimeError, match="budget of 157"):
        opt.ask()


def test_budget_cut_round_must_be_told_back():
    opt = make_optimizer("random", 2, 0, 1, 10, np.random.default_rng(0), 5, max_evals=15)
    X = opt.ask()
    opt.tell(X, np.ones(10))
    X = opt.ask()
    assert len(X) == 5  # the cut round
    with pytest.raises(ValueError, match="points returned by ask"):
        opt.tell(X + 0.5, np.zeros(5))
    opt.tell(X, np.zeros(5))
    assert opt.done() and opt.result().f_best == 0.0 and opt.iteration == 2
    with pytest.raises(ValueError, match="max_evals must be >= 1"):
        make_optimizer("random", 2, 0, 1, 10, np.random.default_rng(0), 5, max_evals=0)


def test_compare_equal_evaluations_liu(tmp_path):
    """Liu Tables 2-7 at equal cost: every algorithm (SCA-HHO included) gets pop x iterations evaluations, and the
    table reports evaluations beside iterations; the papers' per-iteration budget stays available."""
    from design_loop.compare import CompareConfig, markdown_table, run_comparison, summarize

    base = dict(study="liu_eq", problem="exo_liu2024", algorithms=("scahho", "pso", "aoa", "woa", "random"), pop=12,
                iterations=6, seeds=2, workers=1, table="liu", variants={"5:5": (0.5, 0.5)})
    cfg = CompareConfig(**base)
    recs = summarize(cfg, run_comparison(cfg, tmp_path / "eq", progress=False))
    assert {(r["n_evals_min"], r["n_evals_max"]) for r in recs} == {(72, 72)}
    assert "equal budgets of 72 evaluations" in markdown_table(cfg, recs)
    per_iter = CompareConfig(**base, budget="iterations")
    recs2 = {r["algorithm"]: r for r in summarize(per_iter, run_comparison(per_iter, tmp_path / "it", progress=False))}
    assert recs2["scahho"]["n_evals_max"] > 72 and recs2["pso"]["n_evals_max"] == 72
    assert all(r["iterations_mean"] == 6 for r in recs2.values())
    with pytest.raises(Exception, match="budget must be"):
        CompareConfig(**base, budget="wallclock")
