import numpy as np
import pytest

from srl_gym.human import make_human
from srl_gym.robot import SRLStructure
from srl_gym.statics import (
    G,
    STSMotion,
    TriplePendulum,
    max_vertical_support,
    most_demanding_phase,
    sts_braced_force,
)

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
    most (Parietti's near-singular bracing); bending it or bracing anywhere else gives less."""
    phase = most_demanding_phase(PEND, MOTION)
    probe = sts_braced_force(np.array([[0.1, 0.15, 0.15, 0.15, -0.45]]), STRUCT, HUMAN, MOTION, phase)
    q2 = probe.joints_xz[0, 0]
    r = STRUCT.end_effectors["rubber_foot"].contact_offset
    drop = q2[1] - r
    l3 = drop - 0.30 + np.linspace(1e-4, 0.12, 60)  # from just straight to clearly bent
    X = np.column_stack([np.full(60, 0.1), np.full(60, 0.15), l3, np.full(60, 0.15), np.full(60, q2[0])])
    f = sts_braced_force(X, STRUCT, HUMAN, MOTION, phase).force
    assert f[0] > 1000.0 and np.all(np.diff(f) < 0)
    rng = np.random.default_rng(0)
    others = sts_braced_force(rng.uniform([0.1] * 4 + [-0.5], [0.6] * 4 + [0.5], (300, 5)), STRUCT, HUMAN,
                              MOTION, phase).force
    assert f[0] > others.max()


def test_unreachable_contact_gives_zero():
    bf = sts_braced_force(np.array([[0.1, 0.1, 0.1, 0.1, 0.5]]), STRUCT, HUMAN, MOTION)
    assert bf.force[0] == 0.0 and np.isnan(bf.q).all()


def test_motion_validation():
    with pytest.raises(ValueError, match="increase from 0 to 1"):
        STSMotion((0.0, 0.6, 0.5, 1.0), (0,) * 4, (0,) * 4, (0,) * 4, 0.3)
