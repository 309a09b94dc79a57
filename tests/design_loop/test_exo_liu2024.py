import numpy as np
import pytest

from design_loop.problems.exo_liu2024 import ExoWorkspaceProblem, areas, end_point, workspace_points


def test_areas_match_liu_tables_5_7():
    a = areas(np.array([[200.0, 400.0, 400.0]]))
    assert float(a.S_A2[0]) == pytest.approx(1.1187e5, rel=5e-5)  # Tables 5-7
    assert float(a.S_A3[0]) == pytest.approx(3.3662e5, rel=5e-5)
    # printed eq. (12) gives 6.6429e5; the tables print 6.9790e5 (docs/paper_mapping.md)
    assert float(a.S_A1[0]) == pytest.approx(6.6429e5, rel=5e-5)
    assert float(a.workspace_area[0]) == pytest.approx(2 * (6.6429e5 + 1.1187e5), rel=1e-4)


def test_objective_and_length_constraint():
    p = ExoWorkspaceProblem((0.6, 0.4))
    ev = p.evaluate([[200.0, 400.0, 400.0], [100.0, 300.0, 300.0]])
    a = ev.areas
    np.testing.assert_allclose(ev.Z, 2 * 0.6 * (a.S_A1 + a.S_A2) - 0.4 * a.S_A3)  # eq. (15)
    np.testing.assert_array_equal(ev.satisfies_length_constraint, [False, True])  # eq. (20): <= 800 mm
    np.testing.assert_allclose(ev.cost, -ev.Z)
    strict = ExoWorkspaceProblem((0.6, 0.4), enforce_length=True).evaluate([[200.0, 400.0, 400.0]])
    assert strict.cost[0] > 0 > ev.cost[0]


def test_degenerate_and_bad_input():
    a = areas(np.array([[0.0, 0.0, 100.0]]))  # arms cannot meet: no overlap, finite areas
    assert np.isfinite([a.S_A1, a.S_A2, a.S_A3]).all() and a.S_A3[0] == 0.0
    with pytest.raises(ValueError, match="L2 = 450.0 mm is outside"):
        ExoWorkspaceProblem().evaluate([[100.0, 450.0, 100.0]])
    with pytest.raises(ValueError, match="sum to 1"):
        ExoWorkspaceProblem((0.7, 0.4))


def test_monte_carlo_workspace_eq4():
    P = workspace_points([150.0, 200.0, 250.0], n=20_000, rng=np.random.default_rng(0))
    # eq. (4) keeps the end point on the sphere of radius R about the shoulder
    np.testing.assert_allclose(np.linalg.norm(P, axis=1), np.hypot(150.0, 450.0), rtol=1e-12)
    np.testing.assert_allclose(end_point(150.0, 200.0, 250.0, np.zeros(3)), [150.0, 450.0, 0.0])
