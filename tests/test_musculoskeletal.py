"""Musculoskeletal EMG proxy (srl_gym.musculoskeletal): geometry vs the literature, posture dependence, the static
optimisation's consistency and reserves, scaling, determinism, bad input, and the make_emg_proxy contract."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from srl_gym.box_qp import muscle_force_multiples
from srl_gym.emg import EMGProxy, make_emg_proxy
from srl_gym.human import make_human
from srl_gym.musculoskeletal import MusculoskeletalEMG

HUMAN = make_human()
LEG_JOINTS = ("hip_flex_r", "hip_abd_r", "knee_flex_r", "ankle_flex_r",
              "hip_flex_l", "hip_abd_l", "knee_flex_l", "ankle_flex_l")
ARM_JOINTS = ("shoulder_flex_r", "shoulder_abd_r", "shoulder_rot_r", "elbow_flex_r", "wrist_flex_r")


@pytest.fixture(scope="module")
def legs():
    return MusculoskeletalEMG(HUMAN, "legs")


@pytest.fixture(scope="module")
def arm():
    return MusculoskeletalEMG(HUMAN, "right_arm")


def _rot(axis, angle: float) -> np.ndarray:
    """Rotation about the unit ``axis`` by ``angle`` [rad] (scipy's rotation vector: an independent reference)."""
    return Rotation.from_rotvec(np.asarray(axis, dtype=float) * angle).as_matrix()


def _q(emg, **deg):
    q = np.zeros(len(emg.joint_names))
    for k, v in deg.items():
        q[emg.joint_names.index(k)] = np.deg2rad(v)
    return q


def _tau(emg, **nm):
    t = np.zeros(len(emg.joint_names))
    for k, v in nm.items():
        t[emg.joint_names.index(k)] = v
    return t


def _native_arm(emg, q, muscle, joint):
    """Moment arm [m] of a MyoSuite muscle about an srl_gym joint, unscaled (the model's own geometry)."""
    R = emg.moment_arms(q) / emg.length_scale
    return R[emg.myo_muscles.index(muscle), emg.joint_names.index(joint)]


# --------------------------------------------------------------------------------------- geometry vs literature
def test_vastus_lateralis_knee_moment_arm_near_extension(legs):
    """Knee-extensor (patellar-tendon) moment arm near full extension: about 4 cm in cadaver tendon-excursion data
    (Buford et al. 1997, IEEE Trans. Rehabil. Eng. 5:367, ~4-4.5 cm at 0-15 deg) and in the Rajagopal et al. 2016
    / Arnold et al. 2010 lower-limb models whose geometry MyoLeg carries (their validation figures: vasti ~4 cm
    near extension). Tolerance +/- 1 cm (the spread between specimens and studies)."""
    for deg in (0.0, 10.0):
        r = -_native_arm(legs, _q(legs, knee_flex_r=deg), "vaslat_r", "knee_flex_r")  # extension = negative
        assert 0.030 <= r <= 0.050, (deg, r)


def test_soleus_ankle_moment_arm_at_neutral(legs):
    """Achilles-tendon (soleus) plantarflexion moment arm at the neutral ankle: ~4.5-5 cm (Klein et al. 1996,
    J. Biomech. 29:21, tendon excursion ~4-5 cm; Maganaris et al. 1998, J. Physiol. 510:977, in vivo ~4.5-5 cm at
    rest). Reference 4.8 cm +/- 1.0 cm."""
    r = -_native_arm(legs, _q(legs), "soleus_r", "ankle_flex_r")  # plantarflexion = negative
    assert 0.038 <= r <= 0.058, r


def test_biceps_elbow_moment_arm_at_90_deg(arm):
    """Biceps brachii elbow-flexion moment arm at 90 deg: ~4 cm, its peak region (Murray et al. 1995, J. Biomech.
    28:513; Holzbaur et al. 2005, Ann. Biomed. Eng. 33:829, whose geometry MyoArm carries: long and short head
    ~3.5-4.5 cm at 90 deg). Reference 4.0 cm +/- 1.0 cm, forearm supinated (the srl_gym zero posture)."""
    q = _q(arm, elbow_flex_r=90.0)
    for head in ("BIClong", "BICshort"):
        r = _native_arm(arm, q, head, "elbow_flex_r")
        assert 0.030 <= r <= 0.050, (head, r)


@pytest.mark.parametrize("muscle, joint, sign", [
    ("vaslat_r", "knee_flex_r", -1), ("bflh_r", "knee_flex_r", 1), ("gasmed_r", "knee_flex_r", 1),
    ("soleus_r", "ankle_flex_r", -1), ("tibant_r", "ankle_flex_r", 1), ("gasmed_r", "ankle_flex_r", -1),
    ("glmax2_r", "hip_flex_r", -1), ("iliacus_r", "hip_flex_r", 1), ("recfem_r", "hip_flex_r", 1),
    ("glmed2_r", "hip_abd_r", 1), ("addlong_r", "hip_abd_r", -1),
    ("vaslat_l", "knee_flex_l", -1), ("glmed2_l", "hip_abd_l", 1), ("addlong_l", "hip_abd_l", -1),
])
def test_leg_moment_arm_signs(legs, muscle, joint, sign):
    """Each mapped coordinate's direction: the anatomical action of a muscle has the sign of srl_gym's convention
    (positive = flexion, abduction, dorsiflexion)."""
    q = _q(legs, hip_flex_r=20, knee_flex_r=30, hip_flex_l=20, knee_flex_l=30)
    assert sign * _native_arm(legs, q, muscle, joint) > 0.005


@pytest.mark.parametrize("muscle, joint, sign", [
    ("DELT1", "shoulder_flex_r", 1), ("DELT3", "shoulder_flex_r", -1), ("DELT2", "shoulder_abd_r", 1),
    ("INFSP", "shoulder_rot_r", -1), ("SUBSC", "shoulder_rot_r", 1), ("BIClong", "elbow_flex_r", 1),
    ("TRIlat", "elbow_flex_r", -1), ("FCR", "wrist_flex_r", 1), ("ECRL", "wrist_flex_r", -1),
])
def test_arm_moment_arm_signs(arm, muscle, joint, sign):
    q = _q(arm, shoulder_flex_r=30, shoulder_abd_r=45, elbow_flex_r=90)
    assert sign * _native_arm(arm, q, muscle, joint) > 0.003


def test_knee_moment_arms_follow_the_coupled_knee(legs):
    """The dependent knee coordinates (translations, patella) sit on MuJoCo's equality polynomials, and the moment
    arm about knee_flex is -dL/dq along that coupled motion (finite difference of the muscle lengths)."""
    m, d = legs.model, legs.data
    k = legs.joint_names.index("knee_flex_r")
    for deg in (10.0, 60.0, 100.0):
        q = _q(legs, knee_flex_r=deg)
        R = legs.moment_arms(q) / legs.length_scale
        legs._geometry_one(q, None)
        mujoco.mj_forward(m, d)
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert eq.sum() == m.neq and np.abs(d.efc_pos[eq]).max() < 1e-12

        def lengths(x, q0=q):
            qq = q0.copy()
            qq[k] = x
            legs._geometry_one(qq, None)
            return d.ten_length[legs._tendon].copy()

        h = 1e-6
        fd = -(lengths(q[k] + h) - lengths(q[k] - h)) / (2 * h)
        np.testing.assert_allclose(R[:, k], fd, atol=1e-7)
        vl = legs.myo_muscles.index("vaslat_r")
        raw = -d.ten_J[legs._jsel][(legs._jrow == vl) & (legs._jcol == k)]  # knee_angle_r alone, no coupling
        assert abs(R[vl, k] - raw[0]) > 0.005  # the coupling changes the vastus moment arm by > 5 mm


def test_shoulder_mapping_reproduces_the_humerus_orientation(arm):
    """srl_gym's flex-abd-rot hinges -> MyoArm's Y-X-Y coordinates: the model's humerus takes the orientation of
    the srl_gym upper arm, and the shoulder moment arms are -dL/dq in srl_gym coordinates."""
    m, d = arm.model, arm.data
    d.qpos[:] = arm._qpos
    mujoco.mj_kinematics(m, d)
    R0 = d.xmat[arm._humerus].reshape(3, 3).copy()
    rng = np.random.default_rng(3)
    a1, a2, a3 = arm._sh_axes
    for _ in range(5):
        q = np.array([rng.uniform(0.3, 1.5), rng.uniform(0.2, 1.2), rng.uniform(-0.5, 0.5),
                      rng.uniform(0.2, 2.0), rng.uniform(-0.5, 0.5)])
        qi, _ = arm._myo_coordinates(q)
        lo, hi = arm._ind_range[:, 0], arm._ind_range[:, 1]
        assert np.all((qi > lo) & (qi < hi))  # inside the model's ranges: nothing clamped
        R = arm.moment_arms(q) / arm.length_scale
        Rw = d.xmat[arm._humerus].reshape(3, 3) @ R0.T
        Rs = _rot(a1, q[0]) @ _rot(a2, q[1]) @ _rot(a3, q[2])
        np.testing.assert_allclose(Rw, arm._Q @ Rs @ arm._Q.T, atol=1e-4)

        def lengths(x):
            arm._geometry_one(x, None)
            return d.ten_length[arm._tendon].copy()

        for j in range(5):
            e = np.zeros(5)
            e[j] = 1e-6
            np.testing.assert_allclose(R[:, j], -(lengths(q + e) - lengths(q - e)) / 2e-6, atol=1e-6)


def test_arm_straight_up_keeps_finite_moment_arms(arm):
    """Shoulder flexion or abduction of pi (the srl_gym ranges' ends) puts the humerus straight up, MyoArm's second
    Y-X-Y gimbal lock: the elevation is kept 1e-3 rad off it as at the hanging arm, so the moment arms stay those
    of the neighbouring postures (review finding: 7e8 m there before)."""
    for j in (0, 1):
        q = np.array([0.0, 0.0, 0.0, 0.38, 0.11])
        q[j] = np.pi
        near = q.copy()
        near[j] = np.pi - 1e-4
        R, Rn = arm.moment_arms(q), arm.moment_arms(near)
        assert np.isfinite(R).all() and np.abs(R).max() < 0.1
        np.testing.assert_allclose(R, Rn, atol=2e-3)


def test_forces_are_mujocos_muscle_curves(legs):
    """Max active force = F0 x scale x FL x FV of MuJoCo's muscle model with the model's parameters; shortening
    (concentric) lowers it, lengthening raises it."""
    m = legs.model
    k = legs.joint_names.index("knee_flex_r")
    q = _q(legs, knee_flex_r=60)
    vl = legs.myo_muscles.index("vaslat_r")
    iso = legs.geometry(q)
    L = legs.data.ten_length[legs._tendon[vl]]
    gain = mujoco.mju_muscleGain(L, 0.0, m.actuator_lengthrange[vl], m.actuator_acc0[vl], m.actuator_gainprm[vl, :9])
    assert iso.max_force[vl] == pytest.approx(-gain * legs.force_scale, rel=1e-12)
    qd = np.zeros(8)
    qd[k] = -2.0  # knee extending: the vasti shorten
    conc = legs.geometry(q, qd).max_force[vl]
    qd[k] = 2.0
    ecc = legs.geometry(q, qd).max_force[vl]
    assert conc < iso.max_force[vl] < ecc


@pytest.mark.parametrize("limb", ["legs", "right_arm"])
def test_muscle_curves_equal_mujocos_own_functions(limb, legs, arm):
    """The compiled force-length-velocity and passive curves equal mujoco.mju_muscleGain / mju_muscleBias (the
    functions mj_fwdActuation evaluates) at every muscle over lengths across and beyond the active range and
    velocities from fast shortening to fast lengthening (MyoArm's supraspinatus has passive parameters of its
    own)."""
    emg = legs if limb == "legs" else arm
    m = emg.model
    rng = np.random.default_rng(5)
    N, J = m.nu, len(emg.joint_names)
    for _ in range(20):
        lens = m.actuator_lengthrange[:, 0] + rng.uniform(-0.3, 1.3, N) * np.ptp(m.actuator_lengthrange, axis=1)
        G = rng.normal(0.0, 0.05, (N, J))
        qd = rng.uniform(-8.0, 8.0, J)
        ten = np.zeros(m.ntendon)
        ten[emg._tendon] = lens
        f = muscle_force_multiples(G, qd, ten, emg._tendon, emg._prm, emg._bprm, emg._lr0, emg._L0, emg._L0b)
        vel = G @ qd
        for i in range(N):
            f0 = m.actuator_gainprm[i, 2]
            gain = mujoco.mju_muscleGain(lens[i], vel[i], m.actuator_lengthrange[i], m.actuator_acc0[i],
                                         m.actuator_gainprm[i, :9])
            bias = mujoco.mju_muscleBias(lens[i], m.actuator_lengthrange[i], m.actuator_acc0[i],
                                         m.actuator_biasprm[i, :9])
            assert f[0, i] == pytest.approx(-gain / f0, rel=1e-12, abs=1e-14)
            assert f[1, i] == pytest.approx(-bias / f0, rel=1e-12, abs=1e-14)
    assert (f[0] == 0).any() and (f[0] > 0).any() and (f[1] > 0).any()  # every branch was visited


# --------------------------------------------------------------------------------------- posture dependence
def test_same_knee_torque_different_vastus_activation_at_10_and_90_deg():
    """The torque-share proxy gives vastus lateralis = 1.184 tau/MVC at every angle; here the knee-extension
    capacity of the vasti (sum r F_max) changes with the knee angle and the activation moves the opposite way."""
    emg = MusculoskeletalEMG(HUMAN, "legs", passive=False)  # geometry alone
    k = emg.joint_names.index("knee_flex_r")
    vasti = [emg.myo_muscles.index(n) for n in ("vaslat_r", "vasmed_r", "vasint_r")]
    tau = _tau(emg, knee_flex_r=-60.0)
    act, cap = {}, {}
    for deg in (10.0, 90.0):
        q = _q(emg, knee_flex_r=deg)
        g = emg.geometry(q)
        cap[deg] = float(-(g.moment_arms[vasti, k] * g.max_force[vasti]).sum())
        act[deg] = emg.activations(tau, q)[0][emg.index("vastus_lateralis_r")]
    assert abs(act[90.0] / act[10.0] - 1.0) > 0.05
    assert np.sign(act[90.0] - act[10.0]) == np.sign(cap[10.0] - cap[90.0])
    assert act[90.0] > act[10.0]  # this model: the vasti moment arm falls from ~4 cm to ~2.3 cm by 90 deg


def test_passive_forces_enter_the_torque_balance(legs):
    q = _q(legs, hip_flex_r=90, knee_flex_r=90, hip_flex_l=90, knee_flex_l=90)
    sol = legs.solve(np.zeros(8), q)
    g = legs.geometry(q)
    np.testing.assert_allclose(sol.passive_torque, g.moment_arms.T @ g.passive_force, rtol=1e-12)
    assert np.abs(sol.passive_torque).max() > 1.0  # seated: stretched hamstrings / glutei pull
    # zero net torque at a posture with passive torque needs muscle activity against it
    assert sol.muscles.max() > 0.0


# --------------------------------------------------------------------------------------- consistency, reserves
@pytest.mark.parametrize("limb", ["legs", "right_arm"])
def test_feasible_torques_are_reproduced_without_reserve(limb, legs, arm):
    emg = legs if limb == "legs" else arm
    rng = np.random.default_rng(7)
    cap = np.array([min(HUMAN.joints[j].torque_limits) for j in emg.joint_names])
    n_ok = 0
    for _ in range(25):
        q = np.array([rng.uniform(*HUMAN.joints[j].range) for j in emg.joint_names]) * 0.4
        tau = rng.uniform(-0.15, 0.15, len(cap)) * cap
        sol = emg.solve(tau, q)
        g = emg.geometry(q)
        produced = g.moment_arms.T @ (g.max_force * sol.muscles + g.passive_force)
        assert np.all((sol.muscles >= 0) & (sol.muscles <= 1))
        np.testing.assert_allclose(produced + sol.reserve, tau, rtol=0, atol=1e-6 * np.abs(tau).max())
        if not sol.reserve.any():
            n_ok += 1
            np.testing.assert_allclose(produced, tau, rtol=0, atol=1e-6 * np.abs(tau).max())
            # optimality (KKT of min sum a^2): a = clip(A^T lam) for one multiplier vector lam
            A = g.moment_arms.T * g.max_force
            free = (sol.muscles > 1e-9) & (sol.muscles < 1 - 1e-9)
            lam = np.linalg.lstsq(A[:, free].T, sol.muscles[free], rcond=None)[0]
            z = lam @ A
            assert np.all(z[sol.muscles <= 1e-9] <= 1e-6) and np.all(z[sol.muscles >= 1 - 1e-9] >= 1 - 1e-6)
    assert n_ok >= 20  # at 15 % of the human's strength nearly every sample is feasible


def test_reserve_is_exactly_the_excess_of_a_single_joint():
    """Dorsiflexion beyond what the dorsiflexors can give (tibialis anterior, EDL, EHL all at 1; they cross no
    other srl_gym joint): the ankle's reserve is the excess, every other joint's reserve is zero."""
    emg = MusculoskeletalEMG(HUMAN, "legs", passive=False)
    q = _q(emg, ankle_flex_r=-10)
    g = emg.geometry(q)
    a = emg.joint_names.index("ankle_flex_r")
    dorsi = g.moment_arms[:, a] > 0
    assert np.abs(np.delete(g.moment_arms[dorsi], a, axis=1)).max() < 1e-12  # round-off only
    capacity = float(g.moment_arms[dorsi, a] @ g.max_force[dorsi])
    sol = emg.solve(_tau(emg, ankle_flex_r=capacity + 25.0), q)
    assert sol.reserve[a] == pytest.approx(25.0, rel=1e-9)
    assert np.all(np.delete(sol.reserve, a) == 0.0)
    assert np.all(sol.muscles[dorsi] == 1.0) and np.all(sol.muscles[~dorsi] < 1e-12)
    below = emg.solve(_tau(emg, ankle_flex_r=0.9 * capacity), q)
    assert np.all(below.reserve == 0.0)


@pytest.mark.parametrize("limb", ["legs", "right_arm"])
def test_infeasible_reserve_is_the_smallest(limb, legs, arm):
    """Torques far beyond the muscles: tau - reserve is producible and the reserve is normal to the torque zonotope
    there (muscles it could still help are saturated, those that would add to it are off): the least reserve in
    MVC-normalised units, i.e. exactly the excess."""
    emg = legs if limb == "legs" else arm
    rng = np.random.default_rng(11)
    sigma = emg._sigma
    cap = np.array([max(HUMAN.joints[j].torque_limits) for j in emg.joint_names])
    for _ in range(6):
        q = np.array([rng.uniform(*HUMAN.joints[j].range) for j in emg.joint_names]) * 0.4
        tau = rng.uniform(-3.0, 3.0, len(cap)) * cap
        sol = emg.solve(tau, q)
        g = emg.geometry(q)
        A = g.moment_arms.T * g.max_force
        assert np.abs(sol.reserve).max() > 1.0
        np.testing.assert_allclose(A @ sol.muscles + sol.passive_torque + sol.reserve, tau, atol=1e-9 * np.abs(
            tau).max())
        n = (sol.reserve / sigma ** 2) @ A  # normal in the normalised metric, per muscle
        tol = 1e-9 * np.abs(n).max()
        assert np.all(sol.muscles[n > tol] == 1.0) and np.all(sol.muscles[n < -tol] == 0.0)


# --------------------------------------------------------------------------------------- scaling, symmetry, groups
def test_scaling_with_height_mass_sex_and_strength():
    small = MusculoskeletalEMG(make_human(height=1.55, mass=55.0), "legs")
    tall = MusculoskeletalEMG(make_human(height=1.95, mass=95.0), "legs")
    q = _q(small, knee_flex_r=45, hip_flex_r=30)
    gs, gt = small.geometry(q), tall.geometry(q)
    np.testing.assert_allclose(gt.moment_arms, gs.moment_arms * 1.95 / 1.55, rtol=1e-12)
    np.testing.assert_allclose(gt.max_force, gs.max_force * 95.0 / 55.0, rtol=1e-12)
    np.testing.assert_allclose(gt.fibre_length, gs.fibre_length, rtol=1e-12)
    hs = make_human(height=1.55, mass=55.0).segments
    # MyoLeg's hip-knee and knee-ankle joint centres are 0.404 m and 0.400 m apart
    assert small.length_scale == pytest.approx((hs["thigh_r"].length + hs["shank_r"].length) / 0.8045, rel=1e-3)
    fem = MusculoskeletalEMG(make_human(sex="female"), "legs")
    base = MusculoskeletalEMG(HUMAN, "legs")
    np.testing.assert_allclose(fem.geometry(q).max_force, base.geometry(q).max_force * 0.65, rtol=1e-12)
    weak = MusculoskeletalEMG(make_human("hemiparetic_right"), "legs")
    gw, gb = weak.geometry(q), base.geometry(q)
    right = np.array([n.endswith("_r") for n in weak.myo_muscles])
    np.testing.assert_allclose(gw.max_force[right], gb.max_force[right] * 0.4, rtol=1e-12)
    np.testing.assert_allclose(gw.max_force[~right], gb.max_force[~right], rtol=1e-12)
    np.testing.assert_allclose(gw.passive_force, gb.passive_force, rtol=1e-12)  # passive tissue keeps its stiffness


def test_left_and_right_legs_are_mirror_images(legs):
    q = _q(legs, hip_flex_r=35, hip_abd_r=10, knee_flex_r=50, ankle_flex_r=5)
    q[4:] = q[:4]
    tau = np.array([20.0, -15.0, -40.0, -30.0] * 2)
    a, r = legs.activations(tau, q)
    for name in ("vastus_lateralis", "soleus", "gluteus_medius", "hamstrings"):
        assert a[legs.index(name + "_r")] == pytest.approx(a[legs.index(name + "_l")], rel=1e-9, abs=1e-12)


def test_group_keys_shared_with_the_torque_share_model(legs, arm):
    ts = set(EMGProxy(HUMAN).muscle_names)
    for name in ("vastus_lateralis", "rectus_femoris", "hamstrings", "tibialis_anterior", "soleus",
                 "medial_gastrocnemius", "gluteus_maximus", "gluteus_medius", "iliopsoas", "adductors"):
        assert name + "_r" in legs.muscle_names and name + "_l" in legs.muscle_names and name + "_r" in ts
    for name in ("biceps_brachii", "anterior_deltoid", "infraspinatus", "triceps", "brachialis",
                 "middle_deltoid", "posterior_deltoid", "pectoralis_major", "latissimus_dorsi", "subscapularis"):
        assert name + "_r" in arm.muscle_names and name + "_r" in ts
    left = MusculoskeletalEMG(HUMAN, "left_arm")
    assert left.joint_names == tuple(j[:-2] + "_l" for j in ARM_JOINTS)
    assert "biceps_brachii_l" in left.muscle_names
    W = legs.group_matrix
    np.testing.assert_allclose(W.sum(axis=1), 1.0)
    gm = W[legs.index("gluteus_maximus_r")]
    assert {legs.myo_muscles[i] for i in np.flatnonzero(gm)} == {"glmax1_r", "glmax2_r", "glmax3_r"}


# --------------------------------------------------------------------------------------- determinism, batch
def test_deterministic_and_batch_equals_sequence():
    q = np.deg2rad(np.array([[20, 5, 40, 0, 10, 0, 30, -5], [60, 0, 80, 10, 40, -5, 60, 0],
                             [0, 0, 5, -20, -10, 10, 10, 5]], float))
    tau = np.array([[30, -10, -50, -20, 10, 5, -30, -10], [-60, 20, -90, -40, 15, -5, -20, 5],
                    [5, 5, 10, -60, -10, -10, -5, -70]], float)
    e1, e2 = MusculoskeletalEMG(HUMAN, "legs"), MusculoskeletalEMG(HUMAN, "legs")
    seq1 = [e1.activations(t, x) for t, x in zip(tau, q)]
    seq2 = [e2.activations(t, x) for t, x in zip(tau, q)]
    for (a1, r1), (a2, r2) in zip(seq1, seq2):
        assert np.array_equal(a1, a2) and np.array_equal(r1, r2)
    A, R = e1.activations(tau, q)
    assert A.shape == (3, len(e1.muscle_names)) and R.shape == (3, 8)
    np.testing.assert_allclose(A, np.array([a for a, _ in seq1]), atol=1e-10)
    A2, _ = e2.activations(tau.reshape(3, 1, 8), q.reshape(3, 1, 8))
    np.testing.assert_allclose(A2[:, 0], A, atol=1e-12)


# --------------------------------------------------------------------------------------- bad input
def test_bad_input_names_the_value(legs):
    with pytest.raises(ValueError, match=r"tau must have shape \(\.\.\., 8\).*got shape \(5,\)"):
        legs.activations(np.zeros(5), np.zeros(5))
    with pytest.raises(ValueError, match=r"q must have the shape of tau \(8,\), got \(3, 8\)"):
        legs.activations(np.zeros(8), np.zeros((3, 8)))
    bad = np.zeros(8)
    bad[2] = np.nan
    with pytest.raises(ValueError, match=r"tau contains NaN or inf \(joint knee_flex_r, sample 0\)"):
        legs.activations(bad, np.zeros(8))
    with pytest.raises(ValueError, match=r"q contains NaN or inf \(joint knee_flex_r"):
        legs.activations(np.zeros(8), bad)
    with pytest.raises(ValueError, match=r"qd contains NaN or inf"):
        legs.activations(np.zeros(8), np.zeros(8), bad)
    with pytest.raises(ValueError, match="limb = 'torso'; allowed: legs, right_leg"):
        MusculoskeletalEMG(HUMAN, "torso")
    # the env step's path checks only lengths and finiteness, and the lengths strictly (its kernels read J values)
    with pytest.raises(ValueError, match=r"must have 8 values .* got 7, 8, None"):
        legs.step_activations(np.zeros(7), np.zeros(8))
    with pytest.raises(ValueError, match=r"must have 8 values .* got 8, 9, 8"):
        legs.step_activations(np.zeros(8), np.zeros(9), np.zeros(8))
    with pytest.raises(ValueError, match="NaN or inf"):
        legs.step_activations(np.full(8, np.nan), np.zeros(8))
    proxy = make_emg_proxy(HUMAN, "musculoskeletal", ("hip_flex_r", "knee_flex_r", "ankle_flex_r"))
    with pytest.raises(ValueError, match=r"must have 3 values .* got 2, 3, None"):
        proxy.step_activations(np.zeros(2), np.zeros(3))


# --------------------------------------------------------------------------------------- the selector
def test_make_emg_proxy_gives_one_contract():
    ts = make_emg_proxy(HUMAN, "torque_share", LEG_JOINTS)
    ms = make_emg_proxy(HUMAN, "musculoskeletal", LEG_JOINTS)
    q = _q(ms.parts["legs"], knee_flex_r=40, knee_flex_l=40)
    tau = np.array([10.0, 0, -60, -20, 10, 0, -60, -20])
    for proxy in (ts, ms):
        assert proxy.joint_names == LEG_JOINTS
        a, r = proxy.activations(tau, q)
        assert a.shape == (len(proxy.muscle_names),) and r.shape == (8,)
        assert np.all(r == 0.0)
        assert 0 < proxy.as_dict(a)["vastus_lateralis_r"] < 1
        proxy.reset()
        twin = proxy.twin()
        np.testing.assert_allclose(twin.activations(tau, q)[0], proxy.activations(tau, q)[0], atol=1e-10)
    # torque share: q is ignored and the activations are EMGProxy's
    full = np.zeros(len(HUMAN.joints))
    for j, v in zip(LEG_JOINTS, tau):
        full[list(HUMAN.joints).index(j)] = v
    np.testing.assert_allclose(ts.activations(tau, q)[0], EMGProxy(HUMAN).activations(full), atol=1e-12)
    big = np.zeros(8)
    big[2] = -2000.0  # far beyond the knee extensors' MVC shares
    a, r = ts.activations(big)
    assert a[ts.index("vastus_lateralis_r")] == 1.0 and r[2] < -1000.0
    # a subset of a limb (sit-to-stand's sagittal hinges), two limbs at once
    sts = make_emg_proxy(HUMAN, "musculoskeletal", ("ankle_flex_r", "knee_flex_r", "hip_flex_r"))
    a, r = sts.activations(np.array([-20.0, -60.0, 30.0]), np.deg2rad([5.0, 80.0, 70.0]))
    assert a[sts.index("vastus_lateralis_r")] > 0 and r.shape == (3,)
    both = make_emg_proxy(HUMAN, "musculoskeletal", ("elbow_flex_r", "knee_flex_l"))
    a, _ = both.activations(np.array([20.0, -40.0]), np.deg2rad([90.0, 45.0]))
    assert a[both.index("biceps_brachii_r")] > 0 and a[both.index("vastus_lateralis_l")] > 0
    knee_only = make_emg_proxy(HUMAN, "musculoskeletal", ("knee_flex_l",))
    a_knee, _ = knee_only.activations(np.array([-40.0]), np.deg2rad([45.0]))
    for name in knee_only.muscle_names:  # the same legs model, the other joints at 0 rad with zero torque
        assert a[both.index(name)] == pytest.approx(a_knee[knee_only.index(name)], abs=1e-12)


def test_make_emg_proxy_errors():
    with pytest.raises(ValueError, match="emg model = 'opensim'; allowed: torque_share, musculoskeletal"):
        make_emg_proxy(HUMAN, "opensim")
    with pytest.raises(ValueError, match="joint 'lumbar_flex' has no counterpart in the musculoskeletal model"):
        make_emg_proxy(HUMAN, "musculoskeletal", ("lumbar_flex", "knee_flex_r"))
    with pytest.raises(ValueError, match="unknown human joint 'knee_r'"):
        make_emg_proxy(HUMAN, "torque_share", ("knee_r",))
    ms = make_emg_proxy(HUMAN, "musculoskeletal", ("knee_flex_r",))
    with pytest.raises(ValueError, match="needs the joint angles q"):
        ms.activations(np.array([-10.0]))


def test_single_legs_and_no_passive():
    right = MusculoskeletalEMG(HUMAN, "right_leg", passive=False)
    assert right.joint_names == LEG_JOINTS[:4] and len(right.myo_muscles) == 40
    assert all(n.endswith("_r") for n in right.myo_muscles + right.muscle_names)
    q = _q(right, hip_flex_r=90, knee_flex_r=90)
    sol = right.solve(_tau(right, knee_flex_r=-50.0), q)
    assert np.all(sol.passive_torque == 0.0)
    g = right.geometry(q)
    np.testing.assert_allclose((g.moment_arms.T * g.max_force) @ sol.muscles, _tau(right, knee_flex_r=-50.0),
                               atol=1e-9)


def test_hip_mapping_reproduces_the_femur_orientation(legs):
    """srl_gym's hip flex-abd hinges -> MyoLeg's hip_flexion, -hip_adduction (same rotation order): the femur takes
    the srl_gym thigh's orientation (MuJoCo world of MyoLeg: x left, y backward, z up), to the model's own axis
    tilts (< 0.003)."""
    m, d = legs.model, legs.data
    Q = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # srl_gym (forward, left, up) -> MyoLeg world
    d.qpos[:] = legs._qpos
    mujoco.mj_kinematics(m, d)
    femur = {s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "femur" + s) for s in ("_r", "_l")}
    R0 = {s: d.xmat[b].reshape(3, 3).copy() for s, b in femur.items()}
    rng = np.random.default_rng(2)
    for _ in range(4):
        q = np.zeros(8)
        q[[0, 4]] = rng.uniform(-0.4, 1.8, 2)
        q[[1, 5]] = rng.uniform(-0.4, 0.7, 2)
        legs._geometry_one(q, None)
        for s, k in (("_r", 0), ("_l", 4)):
            a1, a2 = HUMAN.joints["hip_flex" + s].axis, HUMAN.joints["hip_abd" + s].axis
            Rs = _rot(a1, q[k]) @ _rot(a2, q[k + 1])
            Rw = d.xmat[femur[s]].reshape(3, 3) @ R0[s].T
            assert np.abs(Rw - Q @ Rs @ Q.T).max() < 3e-3
