import numpy as np
import pytest

from srl_gym.human import make_human
from srl_gym.human_motion import G, STSMotion, TriplePendulum
from srl_gym.robot import SRLStructure
from srl_gym.statics.sts import STSForceModel, max_vertical_support, most_demanding_phase, sts_braced_force

HUMAN = make_human()
STRUCT = SRLStructure.load()
MOTION = STSMotion(
    stages=(0.0, 0.3, 0.45, 1.0), shank=tuple(np.deg2rad([0, 0, 15, 0])), knee=tuple(np.deg2rad([90, 90, 85, 0])),
    trunk_lean=tuple(np.deg2rad([0, 40, 45, 0])), seat_off=0.3,
)
PEND = TriplePendulum.from_human(HUMAN, STRUCT.mount_position(HUMAN)[[0, 2]])


def test_two_link_support_by_hand():
    """Contact at x = 0.3; hip joint at x = 0.1 (38 N m), knee at x = -0.2 (8.3 N m)."""
    joints = np.array([[0.1, 0.8], [-0.2, 0.4]])
    f = max_vertical_support(joints, np.array([0.3, 0.0]), np.array([38.0, 8.3]))
    assert f == pytest.approx(min(38.0 / 0.2, 8.3 / 0.5))  # = 16.6 N, the knee binds
    # a joint straight above the contact carries no moment: only the other one limits
    f = max_vertical_support(np.array([[0.3, 0.8], [-0.2, 0.4]]), np.array([0.3, 0.0]), np.array([38.0, 8.3]))
    assert f == pytest.approx(8.3 / 0.5)
    # a straight vertical leg (singular) bears any load: the cap
    f = max_vertical_support(np.array([[0.3, 0.8], [0.3, 0.4]]), np.array([0.3, 0.0]), np.array([38.0, 8.3]), cap=700)
    assert f == 700


def test_pendulum_masses_and_standing_torques():
    assert PEND.body_weight() == pytest.approx(HUMAN.mass * G)
    t = PEND.gravity_torques(np.array(0.0), np.array(0.0), np.array(0.0))
    for v in t.values():
        assert abs(float(v)) < 1e-9  # upright: every CoM above the joints
    phase = most_demanding_phase(PEND, MOTION)
    assert MOTION.seat_off <= phase < 1.0
    knee = PEND.gravity_torques(*MOTION.angles(np.linspace(MOTION.seat_off, 1, 50)))["knee"]
    assert abs(PEND.gravity_torques(*MOTION.angles(phase))["knee"]) == pytest.approx(np.abs(knee).max(), rel=0.02)


def test_vertical_leg_under_the_waist_gives_the_largest_support():
    """Contact straight below the SRL hip q2: the leg that is (almost) straight and vertical bears the
    most (Parietti's near-singular bracing); bending it or bracing anywhere else gives less. Under the vertical push:
    the default reading's tilted push (max_vertical) lets a bent leg push harder along its own axis."""
    phase = most_demanding_phase(PEND, MOTION)
    vertical = STSForceModel(rule="vertical")
    probe = sts_braced_force(np.array([[0.1, 0.15, 0.15, 0.15, -0.45]]), STRUCT, HUMAN, MOTION, phase, cap=np.inf)
    q2 = probe.joints_xz[0, 0]
    r = STRUCT.end_effectors["rubber_foot"].contact_offset
    drop = q2[1] - r
    l3 = drop - 0.30 + np.linspace(1e-4, 0.12, 60)  # from just straight to clearly bent
    X = np.column_stack([np.full(60, 0.1), np.full(60, 0.15), l3, np.full(60, 0.15), np.full(60, q2[0])])
    f = sts_braced_force(X, STRUCT, HUMAN, MOTION, phase, cap=np.inf, model=vertical).force
    assert f[0] > 1000.0 and np.all(np.diff(f) < 0)
    rng = np.random.default_rng(0)
    others = sts_braced_force(rng.uniform([0.1] * 4 + [-0.5], [0.6] * 4 + [0.5], (300, 5)), STRUCT, HUMAN,
                              MOTION, phase, model=vertical).force
    assert f[0] > others.max()


def test_unreachable_contact_gives_zero():
    bf = sts_braced_force(np.array([[0.1, 0.1, 0.1, 0.1, 0.5]]), STRUCT, HUMAN, MOTION)
    assert bf.force[0] == 0.0 and np.isnan(bf.q).all()


def test_motion_validation():
    with pytest.raises(ValueError, match="increase from 0 to 1"):
        STSMotion((0.0, 0.6, 0.5, 1.0), (0,) * 4, (0,) * 4, (0,) * 4, 0.3)


# ------------------------------------------------------------------------------ Parietti 2014
from srl_gym.statics.bracing import (  # noqa: E402
    ParietiModel,
    floor_contacts,
    load_bearing_efficiency,
    optimal_srl_torques,
    parietti_table1,
    planar_end,
    planar_jacobian,
)


def test_parietti_table1_columns():
    t = parietti_table1()
    for key in ("human_only", "exoskeleton"):
        assert t[key]["tau_h_sq_norm"] == pytest.approx(t[key]["paper_tau_h_sq_norm"], rel=0.01)
        np.testing.assert_allclose(t[key]["tau_h"], t[key]["paper_tau_h"], atol=1.0)
    assert t["srl"]["tau_h_sq_norm"] <= 2097.0
    assert all(abs(a) <= m + 1e-6 for a, m in zip(t["srl"]["tau_r"], (30.0, 40.0, 70.0)))
    assert t["srl"]["contact"][1] == 0.0  # on the floor


def test_planar_jacobian_matches_finite_differences():
    l = (0.5, 0.4)
    a1, a2 = 0.7, -1.1
    J = planar_jacobian(l, a1, a2)
    h = 1e-6
    np.testing.assert_allclose(J[:2, 0], (planar_end(l, a1 + h, a2) - planar_end(l, a1 - h, a2)) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(J[:2, 1], (planar_end(l, a1, a2 + h) - planar_end(l, a1, a2 - h)) / (2 * h), atol=1e-8)


def test_unconstrained_optimum_and_limits():
    m = ParietiModel.load()
    post = m.posture()
    J_H = m.J_H(post)
    J_R = planar_jacobian(m.srl_links, 1.2, 1.3)
    F = np.array([0.0, 50.0, 2.0])
    tau_r, tau_h = optimal_srl_torques(J_H, J_R, F, np.full(3, 1e6))
    np.testing.assert_allclose(tau_r, J_R.T @ F)  # Appendix B: tau_R = J_R^T F_ext
    np.testing.assert_allclose(tau_h, 0.0, atol=1e-9)
    tau_r, tau_h = optimal_srl_torques(J_H, J_R, F, np.array([1.0, 1.0, 1.0]))
    assert np.all(np.abs(tau_r) <= 1.0 + 1e-9) and tau_h @ tau_h > 0


def test_load_bearing_efficiency_rayleigh_bounds():
    m = ParietiModel.load()
    J_H = m.J_H(m.posture())
    assert load_bearing_efficiency(J_H, J_H) == pytest.approx(1.0)  # exoskeleton = human leg
    near_singular = planar_jacobian(m.srl_links, np.pi / 2, 1e-4)
    assert load_bearing_efficiency(near_singular, J_H) < 1e-3  # Parietti eq. 9: a singular SRL bears for free


def test_floor_contacts_within_reach():
    m = ParietiModel.load()
    post = m.posture()
    pts = floor_contacts(m, post)
    assert len(pts) > 10 and np.all(np.linalg.norm(pts - m.hip(post), axis=1) <= 0.8 + 1e-12)


def test_statics_cli_json(capsys):
    import json

    from srl_gym.statics import __main__ as statics_cli

    assert statics_cli.main(["parietti2014", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"human_only", "exoskeleton", "srl"}
    for k in ("human_only", "exoskeleton", "srl"):
        assert len(out[k]["tau_h"]) == 3 and "tau_h_sq_norm" in out[k] and "paper_tau_h_sq_norm" in out[k]
    assert len(out["srl"]["tau_r"]) == 3 and len(out["srl"]["contact"]) == 2


# ------------------------------------------------------------------------ F_H readings (issue 16)
from srl_gym.human_motion import sts_motion  # noqa: E402
from srl_gym.statics.sts import sts_phases, support_direction  # noqa: E402

OPT = np.array([[0.1, 0.4, 0.29, 0.21, 0.19]])


def test_support_direction_vertical_by_hand():
    """tau = bias + F J^T u, |tau| <= limits; vertical u = (0, -1): J^T u = -(J_z row)."""
    J = np.array([[0.3, 0.1], [-0.2, -0.05]])  # d(x, z)/d(q2, q3)
    lim = np.array([108.0, 24.8])
    u, F = support_direction(J, lim, "vertical")
    np.testing.assert_allclose(u, [0.0, -1.0])
    assert F == pytest.approx(min(108.0 / 0.2, 24.8 / 0.05))
    # gravity torques that help the push (same sign as J^T u) widen the budget, opposite ones narrow it
    u, Fb = support_direction(J, lim, "vertical", bias=np.array([0.0, -2.0]))
    assert Fb == pytest.approx(min(108.0 / 0.2, (24.8 + 2.0) / 0.05))
    _, Fc = support_direction(J, lim, "vertical", bias=np.array([0.0, 2.0]))
    assert Fc == pytest.approx(min(108.0 / 0.2, (24.8 - 2.0) / 0.05))
    _, Fz = support_direction(J, lim, "vertical", bias=np.array([0.0, 30.0]))  # cannot even hold itself
    assert Fz == 0.0
    with pytest.raises(ValueError, match="push rule"):
        support_direction(J, lim, "sideways")


def test_max_vertical_rule_tilts_for_more_vertical_force():
    J = np.array([[0.3, 0.1], [-0.2, -0.05]])
    lim = np.array([108.0, 24.8])
    _, Fv = support_direction(J, lim, "vertical")
    u, F = support_direction(J, lim, "max_vertical", cone_deg=60.0)
    assert F * -u[1] >= Fv - 1e-9  # the vertical direction is one of the candidates
    assert abs(np.degrees(np.arctan2(u[0], -u[1]))) <= 60.0 + 1e-9
    # batched: (D, 2, 2) Jacobians give (D, 2) directions
    u2, F2 = support_direction(np.stack([J, 2 * J]), lim, "max_vertical")
    assert u2.shape == (2, 2) and F2[1] == pytest.approx(F2[0] / 2)


def test_profile_aggregate_is_the_binding_posture():
    """F_H (postures="motion", aggregate="profile") = min over postures of F(s) / w(s), Fig. 21's w(s) = 1 at
    seat-off falling linearly with the hip's rise to 0 standing; the SRL weight is subtracted (net support)."""
    motion = sts_motion()
    m = STSForceModel()
    s, w = sts_phases(PEND, motion, m)
    assert s[0] == pytest.approx(motion.seat_off) and s[-1] == 1.0
    assert w[0] == 1.0 and w[-1] == 0.0 and np.all(np.diff(w) <= 1e-12)
    bf = sts_braced_force(OPT, STRUCT, HUMAN, motion, model=m)
    use = w > 1e-9
    assert bf.force[0] == pytest.approx(np.min(bf.per_posture[0] / w[use]))
    # net of the SRL's weight: the ground force is larger by M g at the binding posture
    no_w = sts_braced_force(OPT, STRUCT, HUMAN, motion, model=STSForceModel(own_weight=False))
    assert no_w.force[0] != bf.force[0]
    # a foot that cannot stay on the plate when the human stands (leg too short) gives no support at all
    short = sts_braced_force(np.array([[0.1, 0.2, 0.15, 0.15, 0.19]]), STRUCT, HUMAN, motion, model=m)
    assert short.force[0] == 0.0


def test_force_model_validation():
    with pytest.raises(ValueError, match="sts.torque"):
        STSForceModel(torque="max")
    with pytest.raises(ValueError, match="n_postures"):
        STSForceModel(n_postures=1)


def test_support_direction_one_posture_equals_the_batched_path():
    """The scripted STS controller's one-posture call takes a shorter path; it must return the batched path's
    direction and force exactly (zero levers, an infeasible own-weight bias and both rules included)."""
    rng = np.random.default_rng(3)
    for k in range(400):
        n = int(rng.integers(1, 4))
        J = rng.normal(size=(2, n))
        if k % 7 == 0:
            J[:, 0] = 0.0
        lim = rng.uniform(5.0, 40.0, n)
        g = rng.normal(scale=20.0, size=n) if k % 3 else None
        for rule in ("vertical", "max_vertical"):
            u1, F1 = support_direction(J, lim, rule, g)
            u2, F2 = support_direction(J[None], lim, rule, None if g is None else g[None])
            np.testing.assert_array_equal(u1, u2[0])
            assert F1 == F2[0]
    with pytest.raises(ValueError, match="push rule"):
        support_direction(np.ones((2, 2)), np.ones(2), "sideways")
