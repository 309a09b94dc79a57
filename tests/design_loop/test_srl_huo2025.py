"""Huo et al. (2025) static design problem: readings, objectives, Phi, reproduction windows, CLIs.

Reproduction tests assert values computed here inside stated windows (docs/paper_mapping.md "Readings" gives the
measured numbers); the paper's own numbers are never asserted.
"""

import functools
import json

import numpy as np
import pytest

from design_loop import figures, metrics, readings
from design_loop.problems import OBJECTIVE_NAMES, HuoConfig, SRLDesignProblem
from srl_gym.design import PRESETS
from srl_gym.errors import ConfigError, InvalidDesignError
from srl_gym.statics.sts import STSForceModel

OPT = PRESETS["huo2025_optimal"].to_vector()
BASE = PRESETS["huo2025_baseline"].to_vector()


@pytest.fixture(scope="module")
def problem():
    return SRLDesignProblem()


@pytest.fixture(scope="module")
def random_designs():
    return np.random.default_rng(0).uniform(SRLDesignProblem.xl, SRLDesignProblem.xu, (1000, 5))


def test_default_reading_must_hold(problem, random_designs):
    """Issue 16 "must hold": Phi(optimum)/Phi(baseline) <= 0.85 (paper 0.76) and <= 5 % of 1,000 seeded random
    designs better than the paper's optimum; F_STS carries a real share of Phi at the optimum (issue #3's
    normalisation gave it 0.2 %)."""
    ev = problem.evaluate(np.stack([BASE, OPT]))
    ratio = ev.phi[1] / ev.phi[0]
    assert 0.01 < ratio <= 0.85
    frac = np.mean(problem.evaluate(random_designs).phi < ev.phi[1])
    assert frac <= 0.05
    d = problem.distances(ev.F[1:])[0]
    assert d[8] ** 2 / np.sum(d**2) > 0.2
    assert ev.braced_force[1] > 5 * ev.braced_force[0]  # along the motion the optimum braces, the baseline barely


def test_issue3_reading_is_kept(random_designs):
    """The reading shipped with issue #3 still gives its numbers (Phi 0.4952 -> 0.4519, ~40 % of random designs
    better): the readings change the choices, not the equations."""
    p = SRLDesignProblem("huo2025_issue3")
    ev = p.evaluate(np.stack([BASE, OPT]))
    np.testing.assert_allclose(ev.phi, [0.4952, 0.4519], atol=2e-4)
    np.testing.assert_allclose(ev.braced_force, [27.35, 34.86], atol=0.05)
    frac = np.mean(p.evaluate(random_designs[:300]).phi < ev.phi[1])
    assert 0.3 < frac < 0.5


def test_literal_reading_ratio():
    """D = F - PF unscaled, PF = 0, kappa = 10 N (the independent check of issue 16): ratio ~0.69."""
    ev = SRLDesignProblem("huo2025_literal").evaluate(np.stack([BASE, OPT]))
    assert 0.66 < ev.phi[1] / ev.phi[0] < 0.71


def test_fig10_peaks():
    """Huo Fig. 10: F_H peaks near l2 = 0.4, l3 = 0.3, l4 = 0.2 with the other links at the optimum (and l1 is best
    at its lower bound). The default reading (the Fig. 21 profile along the motion) peaks there, where the leg just
    reaches the plate when the human stands; so does the fig10 reading (F_H at the standing end of STS only)."""
    for name in ("huo2025", "huo2025_fig10"):
        sw = readings.fig10_sweeps(SRLDesignProblem(name), OPT, n=51)
        for k, v in (("l2", 0.40), ("l3", 0.29), ("l4", 0.21)):
            lo, hi = sw[k]["peak_band"]
            assert lo - 0.011 <= v <= hi + 0.011 and hi - lo <= 0.03, (name, k, lo, hi)
        assert sw["l1"]["peak_band"][0] == pytest.approx(0.10), name
        f2 = np.array(sw["l2"]["force"])
        assert f2[np.array(sw["l2"]["values"]) > 0.5].max() < 0.9 * f2.max(), name  # a peak, not a plateau


def test_controller_and_statics_share_the_force_model(problem):
    """The scripted STS controller builds STSForceModel() (contact choice and push rule): it must be the default
    reading's F_H model."""
    assert problem.force_model == STSForceModel()
    assert HuoConfig.load("huo2025").sts.motion == "sit_to_stand"


def test_readings_load_and_differ():
    names = readings.available_readings()
    assert {"huo2025", "huo2025_issue3", "huo2025_literal", "huo2025_fig10"} <= set(names)
    assert "huo2025_table1" not in names
    cfgs = {n: HuoConfig.load(n) for n in names}
    assert len({c.name for c in cfgs.values()}) == len(names)
    assert cfgs["huo2025_fig10"].sts.postures == "standing" and cfgs["huo2025_fig10"].phi.scale is None  # base merged
    assert cfgs["huo2025_hipknee"].srl.lower_ranges_deg["q3"] == (-135.0, 0.0)


def test_printed_equation_readings(problem):
    """eq. (13) as printed rewards perpendicular axes (1 - cos(|cos|) is largest for parallel ones); eq. (18) as
    printed is a fourth power of length; eq. (17) with rho = 1.65."""
    pp = SRLDesignProblem("huo2025_printed")
    X = np.stack([BASE, OPT])
    F0, F1 = problem.evaluate(X).F, pp.evaluate(X).F
    c = 1.0 - F0[:, [1, 5]]  # |cos| of the default reading
    np.testing.assert_allclose(F1[:, [1, 5]], 1.0 - np.cos(c), atol=1e-12)
    r = np.cumsum(X[:, :4], axis=1)
    m = np.array([1.0, 0.521, 0.521, 0.1])
    np.testing.assert_allclose(F1[:, 10], (m * r**4).sum(axis=1))
    np.testing.assert_allclose(F1[:, 9], 1.65 * np.abs(X[:, :4].sum(axis=1) - 0.9))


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


def test_all_objectives_finite_over_random_designs(problem, random_designs):
    ev = problem.evaluate(random_designs[:400])
    assert ev.F.shape == (400, 11)
    assert np.isfinite(ev.F).all() and np.isfinite(ev.phi).all()
    assert (ev.F >= 0).all()


def test_mass_and_inertia_known_answers(problem):
    X = np.stack([OPT, BASE])
    np.testing.assert_allclose(problem.f6(X), [0.208 * 0.1, 0.208 * 0.1])
    r = np.cumsum(OPT[:4])
    assert problem.f7(X)[0] == pytest.approx(1.0 * r[0] ** 2 + 0.521 * r[1] ** 2 + 0.521 * r[2] ** 2 + 0.1 * r[3] ** 2)
    assert problem.f5(np.array([problem.body_weight, 0.0]))[0] == pytest.approx(1.0)  # kappa = 1 BW
    assert problem.f5(np.array([0.0]))[0] == pytest.approx(problem.body_weight / 1.0)  # floored at 1 N


def test_phi_is_the_generational_distance(problem):
    F = np.ones((1, 11))
    assert problem.phi(F)[0] == pytest.approx(np.sqrt(11) / 11)  # unscaled, PF = 0: every d_i = 1
    assert problem.phi(np.zeros((1, 11)))[0] == 0.0
    scaled = SRLDesignProblem("huo2025_issue3")
    Fs = np.array(scaled.config.phi.ideal)[None] + np.array(scaled.config.phi.scale)[None]
    assert scaled.phi(Fs)[0] == pytest.approx(np.sqrt(11) / 11)


def test_bad_input(problem, tmp_path):
    with pytest.raises(InvalidDesignError, match="c = 0.9"):
        problem.evaluate(np.array([0.2, 0.2, 0.2, 0.2, 0.9]))
    bad = tmp_path / "bad.yaml"
    for text, msg in (("workspace:\n  n_sample: 100\n", "did you mean 'n_samples'"),
                      ("phi:\n  scale: [1, 2]\n", "11 values"),
                      ("sts:\n  kappa_n: 10.0\n", "exactly one of kappa_bw"),
                      ("sts:\n  rule: sideways\n", "sideways"),
                      ("srl:\n  lower_ranges_deg: {q2: [0, 10]}\n", "exactly the lower-mode joints"),
                      ("human_arm:\n  ranges_deg: {knee: [0, 10]}\n", "not a joint of the W_h chain"),
                      (f"base: {tmp_path / 'bad.yaml'}\n", "cycle")):
        bad.write_text(text)
        with pytest.raises(ConfigError, match=msg):
            SRLDesignProblem(str(bad))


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


def test_readings_cli(tmp_path, capsys):
    """A reduced run writes the table, the JSON and the figure; bad arguments are one-line errors."""
    out = tmp_path / "rd"
    assert readings.main(["--readings", "huo2025", "huo2025_issue3", "--random", "40", "--iterations", "2",
                          "--pop", "6", "--out", str(out)]) == 0
    data = json.loads((out / "readings.json").read_text())
    recs = {r["reading"]: r for r in data["readings"]}
    assert recs["huo2025_issue3"]["phi_optimum"] == pytest.approx(0.4519, abs=2e-4)
    assert recs["huo2025"]["mscfa"]["evaluations"] == 12 and recs["huo2025"]["random"]["n"] == 40
    md = (out / "readings.md").read_text()
    assert "| huo2025 (default) |" in md and "ratio" in md
    assert (out / "readings.png").stat().st_size > 20_000
    capsys.readouterr()
    assert readings.main(["--readings", "huo2025", "--iterations", "-1", "--out", str(out)]) == 2
    assert "--iterations must be >= 0" in capsys.readouterr().err
    assert readings.main(["--readings", "nonexistent", "--out", str(out)]) == 2
    assert "no design config named 'nonexistent'" in capsys.readouterr().err


@functools.lru_cache(maxsize=1)
def _mscfa_default_reading() -> np.ndarray:
    """MSCFA at the paper's settings (Pop 81, 300 iterations, seed 0) on the default reading (~100 s, run once)."""
    return np.array(readings.run_mscfa(SRLDesignProblem(), 300, 81, 0)["x_best"])


@pytest.mark.slow
def test_mscfa_default_reading_reproduction():
    """MSCFA at the paper's settings on the default reading: l1 and l2 end within 0.05 m of the paper's (0.1, 0.4).
    Also run by ``python -m design_loop.readings``."""
    x = _mscfa_default_reading()
    assert abs(x[0] - 0.10) <= 0.05 and abs(x[1] - 0.40) <= 0.05


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="not reproduced, docs/paper_mapping.md 'Must hold, default reading': under "
                   "the max_vertical push MSCFA ends at l3 + l4 = 0.61 m braced behind the feet (paper 0.5 m)")
def test_mscfa_default_reading_reproduces_the_papers_leg_length():
    """l3 + l4 within 0.05 m of the paper's 0.5 m (the split of l3 + l4 is not determined by the printed model). It
    does not hold (measured 0.614 m, seed 0) and is kept as a strict expected failure: it will report when a
    change of the model makes it hold."""
    x = _mscfa_default_reading()
    assert abs(x[2] + x[3] - 0.50) <= 0.05
