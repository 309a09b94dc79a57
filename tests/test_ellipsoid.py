import math

import numpy as np
import pytest

from srl_gym.ellipsoid import (
    DegenerateWorkspaceError,
    Ellipsoid,
    khachiyan_plain,
    mvee,
    mvee_batch,
    similarity_indices,
)


def _random_rotation(rng, d=3):
    Q, R = np.linalg.qr(rng.normal(size=(d, d)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    return Q


def _surface_points(rng, center, radii, R, n):
    v = rng.normal(size=(n, len(radii)))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return center + (v * radii) @ R.T


@pytest.mark.parametrize("seed", range(5))
def test_recovers_a_known_ellipsoid(seed):
    rng = np.random.default_rng(seed)
    center = rng.uniform(-2, 2, 3)
    radii = np.sort(rng.uniform(0.1, 1.5, 3))[::-1]
    R = _random_rotation(rng)
    P = _surface_points(rng, center, radii, R, 4000)
    P = np.vstack([P, center + 0.5 * (P[:500] - center)])  # interior points change nothing
    e = mvee(P, tol=1e-7)
    np.testing.assert_allclose(e.center, center, atol=1e-3 * radii[0])
    np.testing.assert_allclose(e.semi_axes, radii, rtol=1e-3)
    assert e.volume == pytest.approx(4 / 3 * math.pi * np.prod(radii), rel=1e-3)
    for i in range(3):  # axis directions up to sign
        assert abs(e.axes[:, i] @ R[:, i]) == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("d", [2, 3])
def test_every_point_inside_and_matches_a_convex_solver(d):
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(7 + d)
    for _ in range(3):
        P = rng.normal(size=(60, d)) @ rng.normal(size=(d, d)) + rng.normal(size=d)
        tol = 1e-7
        e = mvee(P, tol=tol)
        assert e.mahalanobis(P).max() <= 1 + tol
        # direct convex solve: max log det A  s.t. ||A p_i + b|| <= 1
        A = cp.Variable((d, d), PSD=True)
        b = cp.Variable(d)
        cons = [cp.norm(A @ P[i] + b) <= 1 for i in range(len(P))]
        cp.Problem(cp.Maximize(cp.log_det(A)), cons).solve(solver=cp.CLARABEL)
        A_cvx = A.value
        c_cvx = -np.linalg.solve(A_cvx, b.value)
        vol_cvx = (4 / 3 * math.pi if d == 3 else math.pi) / np.linalg.det(A_cvx)
        assert e.volume == pytest.approx(vol_cvx, rel=1e-4)
        np.testing.assert_allclose(e.center, c_cvx, atol=1e-4 * e.semi_axes[0])
        np.testing.assert_allclose(e.shape, A_cvx.T @ A_cvx, rtol=1e-3, atol=1e-4 * np.abs(e.shape).max())


def test_hull_batch_and_plain_khachiyan_agree():
    rng = np.random.default_rng(3)
    sets = [rng.normal(size=(500, 3)) * [1.0, 0.5, 0.2] for _ in range(4)]
    batch = mvee_batch(sets, tol=1e-8)
    for P, eb in zip(sets, batch):
        single = mvee(P, tol=1e-8)
        no_hull = mvee(P, tol=1e-8, use_hull=False)
        np.testing.assert_allclose(eb.shape, single.shape, rtol=1e-6)
        np.testing.assert_allclose(no_hull.shape, single.shape, rtol=1e-6)
    plain = khachiyan_plain(sets[0][:200], tol=1e-4)  # plain Khachiyan: slow, so fewer points, looser tol
    assert plain.volume == pytest.approx(mvee(sets[0][:200], tol=1e-8).volume, rel=5e-4)


def test_degenerate_and_bad_input():
    rng = np.random.default_rng(0)
    planar = np.column_stack([rng.normal(size=(200, 2)), np.full(200, 0.3)])
    with pytest.raises(DegenerateWorkspaceError, match="span only 2 of 3 dimensions"):
        mvee(planar)
    with pytest.raises(DegenerateWorkspaceError, match="need >= 4"):
        mvee(rng.normal(size=(3, 3)))
    with pytest.raises(ValueError, match="NaN"):
        mvee(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan], [1, 1, 1.0]]))
    with pytest.raises(ValueError, match="tol"):
        mvee(rng.normal(size=(20, 3)), tol=0.0)
    # the planar set is fine as a 2-D problem in its plane
    e2 = mvee(planar[:, :2])
    assert e2.dim == 2 and e2.volume > 0


def _ellipsoid(rng, d=3):
    return Ellipsoid.from_axes(rng.normal(size=d), np.sort(rng.uniform(0.2, 1.0, d))[::-1], _random_rotation(rng, d))


def test_similarity_of_identical_translated_and_flipped():
    rng = np.random.default_rng(11)
    for d in (2, 3):
        a = _ellipsoid(rng, d)
        f = similarity_indices(a, a)
        np.testing.assert_allclose(f[:3], 0.0, atol=1e-12)  # f1 CD, f2 S-MAD, f3 Obl
        assert f[3] == pytest.approx(1.0)  # f4 is the volume ratio of eq. (15)
        b = _ellipsoid(rng, d)
        t = rng.normal(size=d)
        shifted = [Ellipsoid.from_shape(e.center + t, e.shape) for e in (a, b)]
        np.testing.assert_allclose(similarity_indices(*shifted), similarity_indices(a, b), atol=1e-12)
        flipped = Ellipsoid(b.center, b.shape, b.semi_axes, -b.axes)
        np.testing.assert_allclose(similarity_indices(a, flipped), similarity_indices(a, b), atol=1e-12)


def test_similarity_known_values():
    R = np.eye(3)
    a = Ellipsoid.from_axes([0, 0, 0], [1.0, 0.5, 0.25], R)
    b = Ellipsoid.from_axes([0.3, 0.4, 0], [2.0, 1.0, 0.5], R[:, [1, 0, 2]])  # major axis along y
    f1, f2, f3, f4 = similarity_indices(a, b)
    assert f1 == pytest.approx(0.5)
    assert f2 == pytest.approx(1.0)  # perpendicular semimajor axes
    assert f3 == pytest.approx(0.0, abs=1e-12)  # same shape, Obl = (a-b)(a-c)/a^2 = 0.375 for both
    assert a.oblateness == pytest.approx(0.5 * 0.75)
    assert f4 == pytest.approx(8.0)  # vol_ref / vol_SRL
