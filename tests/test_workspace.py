import numpy as np
import pytest

from srl_gym.design import PRESETS
from srl_gym.human import make_human
from srl_gym.kinematics import srl_chain
from srl_gym.robot import SRLStructure
from srl_gym.workspace import (
    CaneModel,
    cane_workspace,
    floor_height,
    human_hand_workspace,
    srl_workspace,
)

HUMAN = make_human()
STRUCT = SRLStructure.load()
X = np.array([PRESETS["huo2025_optimal"].to_vector(), PRESETS["huo2025_baseline"].to_vector()])
CANE = CaneModel(np.deg2rad(20), tuple(np.deg2rad([-30, 45])), tuple(np.deg2rad([0, 60])))


def test_same_seed_same_points_and_common_random_numbers():
    a = srl_workspace(X, STRUCT, HUMAN, "upper", 2000, seed=3)
    b = srl_workspace(X, STRUCT, HUMAN, "upper", 2000, seed=3)
    np.testing.assert_array_equal(a.points, b.points)
    c = srl_workspace(X, STRUCT, HUMAN, "upper", 2000, seed=4)
    assert not np.allclose(a.points, c.points)
    # common random numbers: a design evaluated alone or inside a population gets the same points
    alone = srl_workspace(X[1:], STRUCT, HUMAN, "upper", 2000, seed=3)
    np.testing.assert_allclose(alone.points[0], a.points[1], atol=1e-14)


def test_upper_workspace_within_reach():
    w = srl_workspace(X, STRUCT, HUMAN, "upper", 5000)
    mount = STRUCT.mount_position(HUMAN)
    reach = np.linalg.norm(w.points - mount, axis=-1)
    assert np.all(reach <= X[:, :4].sum(1)[:, None] + 1e-12)
    assert reach.max() > 0.95 * X[:, :4].sum(1).min()


def test_lower_workspace_is_planar_and_reduced_by_the_floor():
    w = srl_workspace(X, STRUCT, HUMAN, "lower", 5000)
    np.testing.assert_allclose(w.points[..., 1], STRUCT.mount_position(HUMAN)[1], atol=1e-12)
    r = STRUCT.end_effectors["rubber_foot"].contact_offset
    z0 = floor_height(HUMAN)
    kept = w.points[w.reachable]
    assert kept[:, 2].min() - r >= z0 - 1e-12
    assert (~w.reachable).any(), "some samples reach below the floor and must be removed"
    # every joint of the kept samples is above the floor as well
    chain = srl_chain(X, STRUCT, HUMAN, "lower")
    assert chain.point[:, 0, 2].min() > z0
    free = srl_workspace(X, STRUCT, HUMAN, "lower", 5000, floor=False)
    assert free.reachable.all()
    np.testing.assert_array_equal(free.points, w.points)


def test_hand_workspace():
    W = human_hand_workspace(HUMAN, 3000, seed=1)
    shoulder = HUMAN.landmarks["shoulder_r"]
    arm = sum(HUMAN.segments[s].length for s in ("upper_arm_r", "forearm_r")) + HUMAN.segments["hand_r"].com[2] * -1
    d = np.linalg.norm(W - shoulder, axis=1)
    assert d.max() <= arm + 1e-12 and d.max() > 0.95 * arm
    np.testing.assert_array_equal(W, human_hand_workspace(HUMAN, 3000, seed=1))


def test_cane_workspace():
    L = CANE.length(HUMAN)
    assert 0.7 < L < 0.9  # a walking cane for a 1.75 m person
    W = cane_workspace(HUMAN, CANE, 4000)
    assert W[:, 2].min() >= floor_height(HUMAN) - 1e-12
    np.testing.assert_allclose(W[:, 1], HUMAN.landmarks["hand_r"][1])  # sagittal swing
    assert len(W) < 4000  # tips below the floor were removed
    # the fitting posture puts the tip on the floor, straight below the grip
    assert W[:, 2].min() == pytest.approx(floor_height(HUMAN), abs=0.01)
