"""The standing envs' human carries the SRL (issue 17: loads reach the human in every task): the pelvis weld's load
goes through the stance legs (`srl_gym.envs.physics.StanceLegs`), so GraspReach's EMG proxy sees the SRL."""

import gymnasium as gym
import mujoco
import numpy as np

import srl_gym  # noqa: F401
from srl_gym.policy import scripted_controller


def test_stance_legs_carry_everything_the_ground_holds_and_a_forward_load_needs_plantar_and_hip_extension():
    env = gym.make("srl_gym/GraspReach-v0")
    env.reset(seed=0)
    p = env.unwrapped.physics
    m, d = p.model, p.data
    for forward, sign in ((np.pi / 2, -1.0), (-np.pi / 2, 1.0)):  # q2 turns the horizontal limb forward / backward
        mujoco.mj_resetDataKeyframe(m, d, 0)
        d.qpos[p.srl.qadr] = [np.pi / 2, forward, 0.0, 0.0]
        mujoco.mj_forward(m, d)
        d.qacc[:] = 0.0  # static
        legs = p.stance.torques(m, d, p.stance.hanging_torques(m, d, d.qfrc_bias - d.qfrc_passive))
        W = p.stance.ground_wrench(m, d)
        assert W[5] > 0.95 * p.weight  # the feet hold (almost) everything: the objects rest on the table
        srl_x = d.subtree_com[m.body("srl/base").id][0]
        assert np.sign(srl_x) == -sign
        for tau in legs:  # hip flexion, hip abduction, knee flexion, ankle dorsiflexion
            assert np.sign(tau[0]) == sign and np.sign(tau[3]) == sign  # forward load: hip extension, plantarflexion
            assert abs(tau[3]) > 1.0


def test_grasp_reach_emg_with_the_srl_differs_from_unassisted_in_the_statics_direction():
    env = gym.make("srl_gym/GraspReach-v0", design="huo2025_optimal")
    ctrl = scripted_controller(env)
    obs, _ = env.reset(seed=1)
    ctrl.reset()
    u = env.unwrapped
    srl = u.model.body("srl/base").id
    infos, moment = [], []
    for _ in range(200):
        obs, r, term, trunc, info = env.step(ctrl.predict(obs)[0])
        infos.append(info)
        # statics: the SRL's weight about the ankles (x = 0), positive when ahead of them
        moment.append(u.model.body_subtreemass[srl] * u.gravity * u.data.subtree_com[srl][0])
        if term or trunc:
            break
    m = u.episode_metrics(infos)
    ext = [k for k in ("gluteus_maximus_r", "gluteus_maximus_l", "soleus_r", "soleus_l")]
    with_srl = sum(m["emg_mean"][k] for k in ext)
    alone = sum(m["emg_unassisted_mean"][k] for k in ext)
    assert np.mean(moment) > 1.0  # the reaching SRL's weight is ahead of the ankles on average
    assert with_srl > alone + 1e-3  # so the hip extensors and plantarflexors work more than without it
    # the unassisted upright human needs almost no leg torque (its CoM is over the ankles), so % changes are mostly
    # undefined (None); the absolute difference is what the SRL costs
    assert max(abs(m["emg_mean"][k] - m["emg_unassisted_mean"][k]) for k in m["emg_mean"]) > 0.01


def test_a_held_object_loads_the_stance_legs_by_its_weight_through_the_adhesion():
    """MuJoCo applies the gripper's adhesion in joint space, so the weld's cfrc_int sees only the held object's contact
    push. With the adhesion's pull counted (`adhesion_wrench`, checked against MuJoCo's own generalised force on the
    object), the ground carries the human, the SRL and the lifted object, with no horizontal force, and the object
    ahead of the ankles needs plantarflexion (soleus), not dorsiflexion (tibialis anterior)."""
    from srl_gym.envs.physics import adhesion_wrench

    env = gym.make("srl_gym/GraspReach-v0")
    ctrl = scripted_controller(env)
    obs, _ = env.reset(seed=1_000_000)
    ctrl.reset()
    u = env.unwrapped
    for _ in range(220):  # grasped at ~3 s, lifted by 4 s
        obs, _, _, _, info = env.step(ctrl.predict(obs)[0])
    p = u.physics
    m, d = p.model, p.data
    box = m.body("object/box").id
    assert d.xpos[box][2] > 0.9  # lifted off the table (0.82)
    grip = m.actuator("srl/gripper_pressure").id
    ee = int(m.actuator_trnid[grip, 0])
    pull = adhesion_wrench(m, d, ee, float(d.actuator_force[grip]), d.subtree_com[p.stance.pelvis])
    row = np.zeros(m.nv)
    adr, nnz = d.moment_rowadr[grip], d.moment_rownnz[grip]
    row[d.moment_colind[adr:adr + nnz]] = d.actuator_moment[adr:adr + nnz]
    dof = m.jnt_dofadr[m.body_jntadr[box]]
    np.testing.assert_allclose(pull[3:], -row[dof:dof + 3] * d.actuator_force[grip], atol=1e-9)
    assert np.linalg.norm(pull[3:]) > 10.0  # it matters: tens of newtons
    mujoco.mj_rnePostConstraint(m, d)
    W = p.stance.ground_wrench(m, d)
    tree = m.body_rootid == m.body_rootid[p.stance.pelvis]
    weight = (m.body_mass[tree].sum() + m.body_mass[box]) * u.gravity
    assert abs(W[5] - weight) < 0.01 * weight and np.linalg.norm(W[3:5]) < 1.0
    emg = info["emg"]
    assert emg["soleus_l"] > emg["tibialis_anterior_l"] and emg["soleus_r"] > emg["tibialis_anterior_r"]
