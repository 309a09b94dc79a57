"""Huo et al. (2025) static design problem: objectives, Phi, reproduction checks, CLI."""

import json

import numpy as np
import pytest

from design_loop import figures, metrics
from design_loop.problems import OBJECTIVE_NAMES, HuoConfig, SRLDesignProblem
from srl_gym.design import PRESETS
from srl_gym.errors import ConfigError, InvalidDesignError

OPT = PRESETS["huo2025_optimal"].to_vector()
BASE = PRESETS["huo2025_baseline"].to_vector()


@pytest.fixture(scope="module")
def problem():
    return SRLDesignProblem()


def test_reproduction_optimal_beats_baseline(problem):
    """Huo §III: Phi falls from 0.25 (baseline) to 0.19 (optimal). Our values are in the issue note."""
    phi = problem.evaluate(np.stack([BASE, OPT])).phi
    assert phi[1] < phi[0]


def test_same_seed_same_phi_and_population_consistency(problem):
    X = np.random.default_rng(1).uniform(problem.xl, problem.xu, (6, 5))
    a = problem.evaluate(X)
    b = SRLDesignProblem().evaluate(X)
    np.testing.assert_array_equal(a.phi, b.phi)
    np.testing.assert_array_equal(a.F, b.F)
    one = problem.evaluate(X[3])
    np.testing.assert_allclose(one.F[0], a.F[3], rtol=1e-6, atol=1e-9)
    chunked = SRLDesignProblem(chunk=4).evaluate(X)
    np.testing.assert_allclose(chunked.F, a.F, rtol=1e-6, atol=1e-9)


def test_all_objectives_finite_over_1000_random_designs(problem):
    X = np.random.default_rng(2).uniform(problem.xl, problem.xu, (1000, 5))
    ev = problem.evaluate(X)
    assert ev.F.shape == (1000, 11)
    assert np.isfinite(ev.F).all() and np.isfinite(ev.phi).all()
    assert (ev.F >= 0).all()


def test_mass_and_inertia_known_answers(problem):
    X = np.stack([OPT, BASE])
    # f6 = |rho sum l - rho L0|, rho = 0.208 kg/m, L0 = 0.9 m
    np.testing.assert_allclose(problem.f6(X), [0.208 * 0.1, 0.208 * 0.1])
    # f7 = sum m_{i+1} r_i^2: modules q2 (1.0 kg), q3, q4 (0.521 kg), rubber foot 0.1 kg
    r = np.cumsum(OPT[:4])
    assert problem.f7(X)[0] == pytest.approx(1.0 * r[0] ** 2 + 0.521 * r[1] ** 2 + 0.521 * r[2] ** 2 + 0.1 * r[3] ** 2)


def test_phi_is_the_generational_distance(problem):
    F = np.array(problem.config.phi.ideal)[None] + np.array(problem.config.phi.scale)[None]
    assert problem.phi(F)[0] == pytest.approx(np.sqrt(11) / 11)  # every d_i = 1
    assert problem.phi(np.array(problem.config.phi.ideal)[None])[0] == 0.0


def test_braced_force_peaks_like_fig10(problem):
    """Varying one link at a time around the optimum, F_H peaks near l3 = 0.3 and l4 = 0.2 (Fig. 10)."""
    values, F = figures.force_sweep(problem, PRESETS["huo2025_optimal"], n=51)
    assert 0.2 <= values[np.argmax(F[2])] <= 0.4
    assert 0.15 <= values[np.argmax(F[3])] <= 0.3
    assert (F >= 0).all()


def test_bad_input(problem, tmp_path):
    with pytest.raises(InvalidDesignError, match="c = 0.9"):
        problem.evaluate(np.array([0.2, 0.2, 0.2, 0.2, 0.9]))
    bad = tmp_path / "bad.yaml"
    bad.write_text("workspace:\n  n_sample: 100\n")
    with pytest.raises(ConfigError, match="did you mean 'n_samples'"):
        HuoConfig.load(bad)
    bad.write_text("phi:\n  scale: [1, 2]\n")
    with pytest.raises(ConfigError, match="11 values"):
        HuoConfig.load(bad)


def test_metrics_cli_json(capsys):
    assert metrics.main(["--design", "0.10,0.40,0.29,0.21,0.19", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert set(rep) >= {"phi", "objectives", "ellipsoids", "design"}
    assert list(rep["objectives"]) == list(OBJECTIVE_NAMES)
    assert rep["design"] == {"l1": 0.1, "l2": 0.4, "l3": 0.29, "l4": 0.21, "c": 0.19}
    assert metrics.main(["--design", "0.1,0.7,0.3,0.2,0"]) == 2
    assert "l2 = 0.7" in capsys.readouterr().err


def test_figures_cli(tmp_path):
    for name in ("workspace", "indicators", "force"):
        out = tmp_path / f"{name}.png"
        assert figures.main([name, "--design", "huo2025_optimal", "--out", str(out)]) == 0
        assert out.stat().st_size > 20_000
