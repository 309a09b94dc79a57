import numpy as np
import pytest

from srl_gym.emg import EMGProxy
from srl_gym.errors import ConfigError
from srl_gym.human import make_human

HUMAN = make_human()


@pytest.fixture(scope="module")
def emg():
    return EMGProxy(HUMAN)


def _tau(emg, **joints):
    t = np.zeros(len(emg.joint_names))
    for k, v in joints.items():
        t[emg.joint_names.index(k)] = v
    return t


def test_required_groups_exist(emg):
    for base in ("soleus", "medial_gastrocnemius", "vastus_lateralis", "rectus_femoris", "gluteus_maximus",
                 "hamstrings", "biceps_brachii", "triceps", "anterior_deltoid", "infraspinatus"):
        assert base + "_r" in emg.muscle_names and base + "_l" in emg.muscle_names


def test_all_agonists_at_mvc_give_activation_one(emg):
    """A joint torque equal to the MVC in one direction activates that direction's single-joint
    agonists fully (the proxy is calibrated to the strength model)."""
    j = HUMAN.joints["ankle_flex_r"]
    a = emg.activations(_tau(emg, ankle_flex_r=j.torque_limits[1]))  # dorsiflexion MVC
    assert a[emg.index("tibialis_anterior_r")] == pytest.approx(1.0, abs=1e-6)
    a = emg.activations(_tau(emg, elbow_flex_r=-0.5 * HUMAN.joints["elbow_flex_r"].torque_limits[0]))
    assert a[emg.index("triceps_r")] > 0.4 and a[emg.index("biceps_brachii_r")] == 0.0


def test_static_optimisation_solution(emg):
    rng = np.random.default_rng(0)
    cap = np.array([min(HUMAN.joints[j].torque_limits) for j in emg.joint_names])
    for _ in range(20):
        tau = rng.uniform(-0.3, 0.3, size=len(emg.joint_names)) * cap  # within every joint's strength
        a = emg.activations(tau)
        assert (a >= 0).all() and (a <= 1).all()
        np.testing.assert_allclose(emg.M @ a, tau, atol=1e-3)  # nothing saturates; the ridge leaves < 1e-3 N m
        # KKT of min sum a^2 s.t. M a = tau, a >= 0: a = max(0, M^T lam) for some lam
        lam = np.linalg.lstsq(emg.M[:, a > 1e-9].T, a[a > 1e-9], rcond=None)[0]
        assert np.all(emg.M[:, a <= 1e-9].T @ lam <= 1e-6)


def test_biarticular_coupling(emg):
    """Knee extension alone recruits the vasti and rectus femoris; the hip torque of the rectus is then
    cancelled by hip extensors (gluteus maximus, hamstrings)."""
    a = emg.activations(_tau(emg, knee_flex_r=-100.0))
    assert a[emg.index("vastus_lateralis_r")] > a[emg.index("rectus_femoris_r")] > 0
    assert a[emg.index("gluteus_maximus_r")] + a[emg.index("hamstrings_r")] > 0
    assert a[emg.index("vastus_lateralis_l")] < 1e-12


def test_weak_side_needs_more_activation():
    weak = EMGProxy(make_human("hemiparetic_right"))
    tau = _tau(weak, knee_flex_r=-60.0, knee_flex_l=-60.0)
    a = weak.activations(tau)
    assert a[weak.index("vastus_lateralis_r")] == pytest.approx(a[weak.index("vastus_lateralis_l")] / 0.4, rel=1e-6)


def test_batch_equals_sequential_and_saturates(emg):
    rng = np.random.default_rng(1)
    T = rng.normal(size=(30, len(emg.joint_names))) * 20.0
    A = emg.activations(T)
    for t, a in zip(T, A):
        np.testing.assert_allclose(EMGProxy(HUMAN).activations(t), a, atol=1e-5)
    big = emg.activations(_tau(emg, wrist_flex_r=1000.0))
    assert big[emg.index("wrist_flexors_r")] == 1.0  # cannot exceed MVC
    with pytest.raises(ValueError, match="joint torques"):
        emg.activations(np.zeros(5))
    with pytest.raises(ValueError, match="NaN"):
        emg.activations(np.full(len(emg.joint_names), np.nan))


def test_bad_muscle_table(tmp_path):
    (tmp_path / "bad.yaml").write_text("per_side:\n  soleus: {ankle_flex: [-1, 1.5]}\n")
    with pytest.raises(ConfigError, match="share"):
        EMGProxy(HUMAN, tmp_path / "bad.yaml")


def test_warm_started_single_solves_equal_the_batched_solver_and_satisfy_kkt(emg):
    """The env step's path (one torque vector per call, warm-started from the previous call's dual point and active
    set: the compiled active-set step, else Newton) gives the batched solver's activations on a smooth torque
    series and on jumps between unrelated torques, each the KKT point of min sum a^2 s.t. M a = tau, a >= 0
    (a = max(0, M^T lam), M a = tau to the ridge); a reset makes the sequence repeat bit for bit."""
    rng = np.random.default_rng(3)
    fresh = EMGProxy(HUMAN)
    cap = np.array([min(HUMAN.joints[j].torque_limits) for j in emg.joint_names])
    for T in (np.cumsum(rng.normal(0.0, 0.05, size=(40, len(cap))), axis=0) * cap,
              rng.uniform(-0.3, 0.3, size=(20, len(cap))) * cap):
        fresh.reset()
        raw = np.array([fresh._single(t, 1e-8, 50) for t in T])
        np.testing.assert_allclose(np.minimum(np.maximum(raw, 0.0), 1.0), emg.activations(T), atol=1e-6)
        a = np.maximum(raw, 0.0)
        np.testing.assert_allclose(a @ emg.M.T, T, atol=1e-3)  # the ridge's residual is below 1e-3 N m
        fresh.reset()
        again = np.array([fresh._single(t, 1e-8, 50) for t in T])
        assert np.array_equal(raw, again)
    for bad in (np.zeros(len(cap) - 1), np.zeros(len(cap) + 1)):  # the compiled solve must never read past tau
        with pytest.raises(ValueError, match=f"expected {len(cap)} joint torques, got {len(bad)}"):
            fresh.step_activations(bad)
    fresh = EMGProxy(HUMAN)
    cap = np.array([min(HUMAN.joints[j].torque_limits) for j in emg.joint_names])
    T = np.cumsum(rng.normal(0.0, 0.05, size=(60, len(cap))), axis=0) * cap  # a smooth torque series
    seq = np.array([fresh.step_activations(t) for t in T])
    np.testing.assert_allclose(seq, emg.activations(T), atol=1e-6)


def test_pair_step_path_equals_the_full_proxy_restricted_and_rejects_bad_torques():
    """EMGPair's env-step path (the env's joints written into the proxy's vector, the solve and the muscle selection
    in one compiled call) gives the activations of the full vector's step solve at those muscles, bit for bit, and
    a short, long or non-finite torque vector is a clear error that leaves the warm start usable."""
    from srl_gym.envs.base import EMGPair

    joints = ("knee_flex_r", "hip_flex_r", "ankle_flex_r")
    pair = EMGPair(HUMAN, joints)
    ref = EMGProxy(HUMAN, joints=joints)
    cols = [ref.joint_names.index(j) for j in joints]
    mus = [ref.index(m) for m in pair.muscles]
    rng = np.random.default_rng(5)
    full = np.zeros(len(ref.joint_names))
    for t in np.cumsum(rng.normal(0.0, 5.0, size=(30, len(joints))), axis=0):
        full[cols] = t
        assert np.array_equal(pair.activations(t), ref.step_activations(full)[mus])
    for bad, words in ((np.zeros(2), "expected 3 joint torques"), (np.zeros(4), "expected 3 joint torques"),
                       (np.array([1.0, np.nan, 0.0]), "NaN or inf")):
        with pytest.raises(ValueError, match=words):
            pair.activations(bad)
    full[cols] = t
    assert np.array_equal(pair.activations(t), ref.step_activations(full)[mus])
