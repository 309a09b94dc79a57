"""Behaviour kept across the env-layer refactor (issue 17): seeded rollouts of every id equal the ones recorded
before it (``tests/envs/golden_rollouts.py``), except where a change is deliberate (listed below)."""

import numpy as np
import pytest

from golden_rollouts import DATA, STEPS, rollout
from srl_gym.registration import ENVS

#: (id, policy, what) -> why it differs from the pre-refactor recording
DELIBERATE = {
    # the control cost is now on the motors' torques (with the motor noise) in every action mode, not on the action
    ("srl_gym/WELiBotAssist-v0", "random", "reward"): "reward_ctrl on the motors' torques",
    ("srl_gym/WELiBotAssist-v0", "scripted", "reward"): "reward_ctrl on the motors' torques",
    # the SRL's reward_assist = emg_unassisted - emg uses the one definition of "unassisted" (inverse dynamics of the
    # human alone; the standing human's legs carry the pelvis weld's load)
    ("srl_gym/HumanSRL-Gait-v0", "random", "reward"): "unassisted = inverse dynamics of the human alone",
    ("srl_gym/HumanSRL-Gait-v0", "scripted", "reward"): "unassisted = inverse dynamics of the human alone",
    ("srl_gym/HumanSRL-Handover-v0", "random", "reward"): "unassisted = inverse dynamics, stance legs",
    ("srl_gym/HumanSRL-Handover-v0", "scripted", "reward"): "unassisted = inverse dynamics, stance legs",
}
# issue #15's reward audit: SitToStand's EMG weight 1 -> 5 and power weight 0.1 -> 0.05 (the zero action out-scored
# the statics controller); the HumanSRL view's SRL reward contains it
for _id in ("srl_gym/SitToStand-v0", "srl_gym/HumanSRL-SitToStand-v0"):
    for _pol in ("random", "scripted"):
        DELIBERATE[(_id, _pol, "reward")] = "SitToStand reward weights"
# and GaitFollow's track weight 1 -> 0.25, contact weight 0.5 -> 2 (a policy with less stance overlap out-scored the
# replay agent); HumanSRL-Gait is listed above already
for _pol in ("random", "scripted"):
    DELIBERATE[("srl_gym/GaitFollow-v0", _pol, "reward")] = "GaitFollow reward weights"
# 2026-12-20: the IK grasp controller's computed torque uses the SRL block of the inertia (its per-joint gains drove
# a limit cycle); the handover's SRL agent is the same controller up to the lift
for _id in ("srl_gym/GraspReach-v0", "srl_gym/HumanSRL-Handover-v0"):
    for _what in ("obs", "reward"):
        DELIBERATE[(_id, "scripted", _what)] = "IK controller with the SRL inertia block"
#: tolerance: the refactor reorders a few float operations (e.g. d / 0.1 instead of 10 d) and other CPUs round
#: differently (4e-8 after 85 WELiBot steps on a fresh machine); contacts amplify them
ATOL, RTOL = 1e-6, 1e-6


@pytest.fixture(scope="module")
def recorded():
    return np.load(DATA)


@pytest.mark.parametrize("policy", ["random", "scripted"])
@pytest.mark.parametrize("env_id", list(ENVS))
def test_rollout_matches_the_recording(env_id, policy, recorded):
    got = rollout(env_id, policy)
    assert got["obs"].shape[0] == STEPS + 1
    for what in ("obs", "reward", "terminated"):
        ref = recorded[f"{env_id}|{policy}|{what}"]
        if (env_id, policy, what) in DELIBERATE:
            assert got[what].shape == ref.shape
            assert not np.allclose(got[what], ref, rtol=RTOL, atol=ATOL), "listed as changed but unchanged"
            continue
        if what == "terminated":
            np.testing.assert_array_equal(got[what], ref)
        else:
            np.testing.assert_allclose(got[what], ref, rtol=RTOL, atol=ATOL, err_msg=f"{env_id} {policy} {what}")
