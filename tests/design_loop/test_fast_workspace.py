"""Population-batched workspaces and MVEE (design_loop.problems.fast_workspace) against the reference
implementations of srl_gym (srl_workspace, mvee)."""

import numpy as np
import pytest

from design_loop.problems.fast_workspace import AffineWorkspace, MVEEStats, mvee_population
from srl_gym.ellipsoid import DegenerateWorkspaceError, mvee
from srl_gym.human import make_human
from srl_gym.robot import SRLStructure
from srl_gym.workspace import sagittal, srl_workspace

HUMAN = make_human()
STRUCT = SRLStructure.load()
X = np.random.default_rng(5).uniform([0.1] * 4 + [-0.5], [0.6] * 4 + [0.5], (12, 5))


@pytest.mark.parametrize("mode,coords", [("upper", (0, 1, 2)), ("lower", (0, 2))])
def test_affine_workspace_equals_the_product_of_exponentials(mode, coords):
    aw = AffineWorkspace.build(STRUCT, HUMAN, mode, 3000, 4, True, coords=coords)
    ref = srl_workspace(X, STRUCT, HUMAN, mode, 3000, 4, True)
    pts = aw.points(X[:, :4]).transpose(0, 2, 1)
    np.testing.assert_allclose(pts, ref.points[..., list(coords)], atol=1e-12)
    np.testing.assert_array_equal(aw.reachable(X[:, :4]), ref.reachable)
    assert 0.2 < ref.reachable.mean() < 1.0  # the floor rule removes some samples, not all


@pytest.mark.parametrize("mode", ["upper", "lower"])
def test_population_mvee_matches_the_reference(mode):
    aw = AffineWorkspace.build(STRUCT, HUMAN, mode, 4000, 0, True, coords=(0, 1, 2) if mode == "upper" else (0, 2))
    P, V = aw.points(X[:, :4]), aw.reachable(X[:, :4])
    st = MVEEStats()
    E = mvee_population(P, V, tol=1e-7, stats=st)
    for b, e in enumerate(E):
        pts = P[b][:, V[b]].T
        ref = mvee(pts, tol=1e-10)
        np.testing.assert_allclose(e.semi_axes, ref.semi_axes, rtol=1e-6)
        np.testing.assert_allclose(e.center, ref.center, atol=1e-6)
        assert abs(abs(e.major_axis @ ref.major_axis) - 1.0) < 1e-8
        assert e.oblateness == pytest.approx(ref.oblateness, rel=1e-4)
        assert e.mahalanobis(pts).max() <= 1.0 + 1.01e-7  # every point inside (1 + tol)
    assert st.rounds >= 2  # the core set was grown from the first candidates at least once


def test_mvee_population_bad_input():
    P = np.random.default_rng(0).normal(size=(2, 3, 50))
    P[1, 2] = 0.0  # a planar set in 3-D
    with pytest.raises(DegenerateWorkspaceError, match="set 1"):
        mvee_population(P)
    V = np.zeros((2, 50), bool)
    V[:, :3] = True
    with pytest.raises(DegenerateWorkspaceError, match="needs >= 4"):
        mvee_population(np.random.default_rng(1).normal(size=(2, 3, 50)), V)


def test_lower_mode_ranges_override_the_samples():
    r = np.deg2rad([[-30.0, 150.0], [-135.0, 0.0]])
    aw = AffineWorkspace.build(STRUCT, HUMAN, "lower", 2000, 0, True, ranges=r, coords=(0, 2))
    assert aw.theta[:, 1].max() <= 0.0 and aw.theta[:, 0].min() >= np.deg2rad(-30.0)
    with pytest.raises(ValueError, match="increasing"):
        AffineWorkspace.build(STRUCT, HUMAN, "lower", 100, 0, True, ranges=r[::-1, ::-1])
    assert sagittal(np.zeros((1, 3))).shape == (1, 2)


def test_newton_step_survives_a_numerically_singular_system():
    """Near the end of the interior point (u_i, z_i ~ 1e-16) S = I + Psi^T D Psi can be singular to working
    precision (a MSCFA run of the readings crashed with LinAlgError under single-threaded BLAS): the step falls back
    to the symmetric pseudo-inverse and stays the exact Newton step on the well-determined part."""
    from design_loop.problems.fast_workspace import _newton

    rng = np.random.default_rng(0)
    m, r = 8, 3
    Psi = rng.normal(size=(1, m, r))
    PsiT = Psi.transpose(0, 2, 1)
    ua, za = rng.uniform(0.1, 1, (1, m)), rng.uniform(0.1, 1, (1, m))
    rd, rc = rng.normal(size=(1, m)), rng.normal(size=(1, m))
    dinv = ua / za
    S = np.zeros((1, r, r))
    S[0, :2, :2] = np.eye(2)  # exactly singular: np.linalg.solve raises
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(S, PsiT @ rd[..., None])
    du, dz, dnu = _newton(rc, rd, ua, za, dinv, Psi, PsiT, S)
    assert np.isfinite(du).all() and np.isfinite(dz).all() and np.isfinite(dnu).all()
    # with a regular S the fallback is not taken and the step solves the same system as before
    S2 = np.eye(r)[None] + (PsiT * dinv[:, None, :]) @ Psi
    du2, _, _ = _newton(rc, rd, ua, za, dinv, Psi, PsiT, S2)
    R = np.stack([rd + rc / ua, np.ones_like(rd)], axis=-1) * dinv[..., None]
    sol = R - dinv[..., None] * (Psi @ np.linalg.solve(S2, PsiT @ R))
    nu = sol[..., 0].sum(axis=1) / sol[..., 1].sum(axis=1)
    np.testing.assert_allclose(du2, sol[..., 0] - nu[:, None] * sol[..., 1])
