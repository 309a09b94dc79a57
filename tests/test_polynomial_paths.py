"""Polynomial muscle paths (srl_gym.polynomial_paths) and the musculoskeletal proxy's default leg geometry: a known
polynomial is recovered exactly, the fitted MyoLeg paths match MuJoCo's wrapping geometry on postures they were not
fitted to, the activations follow, same seed same fit, and bad input is named."""

import numpy as np
import pytest

from srl_gym.human import make_human
from srl_gym.musculoskeletal import MusculoskeletalEMG
from srl_gym.polynomial_paths import PolynomialPaths, derivative_maps, monomial_exponents, monomials

HUMAN = make_human()


def _known(q):
    """Two 'muscles' over two blocks: a cubic of (q0, q1) and a quadratic of q2 (q3 crossed by nothing)."""
    L = np.array([0.30 + 0.02 * q[0] ** 2 * q[1] - 0.01 * q[1] + 0.004 * q[0] ** 3, 0.25 - 0.03 * q[2] ** 2])
    G = np.array([[0.04 * q[0] * q[1] + 0.012 * q[0] ** 2, 0.02 * q[0] ** 2 - 0.01, 0.0, 0.0],
                  [0.0, 0.0, -0.06 * q[2], 0.0]])
    return L, G


def test_a_polynomial_of_the_fitted_degree_is_recovered_exactly():
    paths = PolynomialPaths(_known, [-1.0, -0.5, 0.0, -1.0], [1.5, 1.0, 2.0, 1.0], [[0, 1], [2, 3]],
                            degree=3, n_fit=200, n_test=50)
    assert paths.error["moment_arm_max_mm"] < 1e-9 and paths.error["length_max_mm"] < 1e-9
    q = np.array([0.7, -0.2, 1.3, 0.4])
    L, G = paths.evaluate(q)
    L0, G0 = _known(q)
    np.testing.assert_allclose(L, L0, atol=1e-12)
    np.testing.assert_allclose(G, G0, atol=1e-12)
    # beyond the box: the value and the derivative at its face (as the exact model's clamped coordinates)
    Lc, Gc = paths.evaluate(np.array([3.0, -0.2, 1.3, 0.4]))
    L1, G1 = _known(np.array([1.5, -0.2, 1.3, 0.4]))
    np.testing.assert_allclose(Lc, L1, atol=1e-12)
    np.testing.assert_allclose(Gc, G1, atol=1e-12)


def test_derivative_maps_differentiate_the_monomials():
    E = monomial_exponents(3, 4)
    assert len(E) == 35 and not E[0].any()  # C(3 + 4, 4) monomials, the constant first
    T = derivative_maps(E)
    x, h = np.array([0.3, -0.7, 0.5]), 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (monomials(x + e, E) - monomials(x - e, E)) / (2 * h)
        np.testing.assert_allclose(T[j] @ monomials(x, E), fd, atol=1e-8)


def test_a_lower_degree_fit_has_a_measured_error():
    paths = PolynomialPaths(_known, [-1.0, -0.5, 0.0, -1.0], [1.5, 1.0, 2.0, 1.0], [[0, 1], [2, 3]],
                            degree=2, n_fit=200, n_test=50)
    assert paths.error["moment_arm_max_mm"] > 1.0  # the cubic terms are missing: the error shows it


def test_bad_boxes_blocks_and_degrees_are_named():
    with pytest.raises(ValueError, match="lo < hi"):
        PolynomialPaths(_known, [0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 1.0, 1.0], [[0, 1], [2, 3]])
    with pytest.raises(ValueError, match="partition"):
        PolynomialPaths(_known, [0.0] * 4, [1.0] * 4, [[0, 1], [2]])
    with pytest.raises(ValueError, match=r"degree = 0 is outside \[1, 10\]"):
        PolynomialPaths(_known, [0.0] * 4, [1.0] * 4, [[0, 1], [2, 3]], degree=0)
    with pytest.raises(ValueError, match="crosses coordinates of two blocks"):
        PolynomialPaths(_known, [0.0] * 4, [1.0] * 4, [[0], [1, 2, 3]], degree=3, n_fit=50, n_test=5)


# ------------------------------------------------------------------------------------------ MyoLeg
@pytest.fixture(scope="module")
def pair():
    return MusculoskeletalEMG(HUMAN, "legs"), MusculoskeletalEMG(HUMAN, "legs", geometry="exact")


def test_default_leg_geometry_is_the_fitted_polynomial_and_the_arm_is_exact(pair):
    assert pair[0].geometry_model == "polynomial" and pair[1].geometry_model == "exact"
    assert MusculoskeletalEMG(HUMAN, "right_arm").geometry_model == "exact"
    with pytest.raises(ValueError, match="legs only"):
        MusculoskeletalEMG(HUMAN, "right_arm", geometry="polynomial")
    with pytest.raises(ValueError, match="geometry = 'fast'; allowed: auto, exact, polynomial"):
        MusculoskeletalEMG(HUMAN, "legs", geometry="fast")


def test_myoleg_paths_match_the_exact_geometry_off_the_fitted_postures(pair):
    """Moment arms of all 80 muscles about the 8 leg joints at 300 postures drawn independently of the fit (seed 11,
    uniform over the MyoLeg coordinate ranges): RMS <= 0.3 mm, 99th percentile <= 1.5 mm, lengths within 2 mm;
    the vastus lateralis about the knee and the soleus about the ankle (the papers' electrodes) within 2 mm
    everywhere (their peaks: ~45-50 mm)."""
    poly, exact = pair
    rng = np.random.default_rng(11)
    lo, hi = poly.paths.lo, poly.paths.hi
    Q = lo + rng.uniform(size=(300, 8)) * (hi - lo)
    Rp, Re = poly.moment_arms(Q) / poly.length_scale, exact.moment_arms(Q) / exact.length_scale
    err = np.abs(Rp - Re)
    assert np.sqrt(np.mean(err ** 2)) <= 0.3e-3
    assert np.percentile(err, 99) <= 1.5e-3
    for muscle, joint in (("vaslat_r", "knee_flex_r"), ("soleus_l", "ankle_flex_l")):
        i, j = poly.myo_muscles.index(muscle), poly.joint_names.index(joint)
        assert err[:, i, j].max() <= 2e-3, (muscle, err[:, i, j].max())
    Lp = np.array([poly.paths.evaluate(q)[0] for q in Q[:50]])
    Le = np.array([exact._exact_paths(q)[0] for q in Q[:50]])
    assert np.abs(Lp - Le).max() <= 2e-3
    assert poly.paths.error["moment_arm_rms_mm"] <= 0.3  # the fit's own held-out figure agrees


def test_myoleg_polynomial_activations_follow_the_exact_ones(pair):
    """Static optimisation on the two geometries along a sit-to-stand-like sweep (knees 90 -> 5 deg, hips 80 -> 5
    deg, knee- and hip-extension and plantarflexion torques): the papers' muscles within 3 % (+ 0.002) of the exact
    geometry's activation (measured: <= 2.3 %, largest at 90 deg of knee flexion)."""
    poly, exact = pair
    for s in np.linspace(0.0, 1.0, 9):
        q = np.deg2rad(np.array([80 - 75 * s, 2, 90 - 85 * s, 5 - 5 * s] * 2))
        tau = np.array([-50.0 * (1 - s), 0.0, -60.0 * (1 - s) - 5, -15.0] * 2)
        ap, _ = poly.activations(tau, q)
        ae, _ = exact.activations(tau, q)
        for name in ("vastus_lateralis_r", "rectus_femoris_r", "gluteus_maximus_l", "soleus_l"):
            k = poly.index(name)
            assert abs(ap[k] - ae[k]) <= 0.03 * ae[k] + 0.002, (s, name, ap[k], ae[k])
            assert ae[k] > 0.0 or name == "rectus_femoris_r"


def test_the_fit_is_deterministic():
    a = PolynomialPaths(_known, [-1.0, -0.5, 0.0, -1.0], [1.5, 1.0, 2.0, 1.0], [[0, 1], [2, 3]], degree=2,
                        n_fit=80, n_test=10)
    b = PolynomialPaths(_known, [-1.0, -0.5, 0.0, -1.0], [1.5, 1.0, 2.0, 1.0], [[0, 1], [2, 3]], degree=2,
                        n_fit=80, n_test=10)
    for x, y in zip(a.blocks, b.blocks):
        assert np.array_equal(x.K, y.K)
