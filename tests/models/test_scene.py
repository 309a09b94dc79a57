"""The compiled MuJoCo scene agrees with the analytic models it is built from."""

import mujoco
import numpy as np
import pytest

from conftest import random_designs
from srl_gym.design import PRESETS, SRLDesign
from srl_gym.errors import InvalidDesignError
from srl_gym.human import SIDE_SUFFIX, HumanConfig, make_human
from srl_gym.kinematics import (
    expand_locked,
    forward_kinematics,
    human_arm_chain,
    human_leg_chain,
    joint_positions,
    srl_chain,
    transform_points,
)
from srl_gym.models import CAMERAS, TASKS, build_scene, make_scene
from srl_gym.robot import SRLStructure, body_mass_properties, srl_parts, srl_total_mass

STRUCT = SRLStructure.load()
HUMAN = make_human()
TASK_OF_MODE = {"upper": "grasp_reach", "lower": "sit_to_stand"}  # fixed root / free root


def _random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _pelvis_pose(model, data):
    b = model.body("human/pelvis").id
    return data.xmat[b].reshape(3, 3).copy(), data.xpos[b].copy()


def _set_random_state(model, data, rng):
    """Random joint angles within range for every hinge; random pelvis pose if it is free."""
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            data.qpos[adr : adr + 3] = rng.uniform(-1, 1, 3) + [0, 0, 1]
            data.qpos[adr + 3 : adr + 7] = _random_quat(rng)
        else:
            lo, hi = model.jnt_range[j]
            data.qpos[adr] = rng.uniform(lo, hi)
    mujoco.mj_kinematics(model, data)


@pytest.mark.parametrize("mode", ["upper", "lower"])
def test_srl_sites_equal_analytic_fk(mode, rng):
    """50 random designs x 20 random configurations: every SRL joint site and the end effector."""
    X = random_designs(rng, 50)
    worst = 0.0
    for x in X:
        design = SRLDesign.from_vector(x)
        model = build_scene(design, HUMAN, TASK_OF_MODE[mode])
        data = mujoco.MjData(model)
        chain = srl_chain(design, STRUCT, HUMAN, mode)
        full = srl_chain(design, STRUCT, HUMAN, "upper")
        free = [f"srl/{STRUCT.joint_names[i]}" for i in STRUCT.free_joints(mode)]
        sites = [f"srl/site_{n}" for n in STRUCT.joint_names] + ["srl/site_ee"]
        for _ in range(20):
            _set_random_state(model, data, rng)
            theta = np.array([data.qpos[model.joint(n).qposadr[0]] for n in free])
            R, t = _pelvis_pose(model, data)
            # all joint sites from the unlocked chain with the locked angles inserted
            expected = transform_points(joint_positions(full, expand_locked(STRUCT, mode, theta)[None])[0, 0], R, t)
            tool = transform_points(forward_kinematics(chain, theta[None])[0, 0], R, t)
            got = np.array([data.site(s).xpos for s in sites])
            worst = max(worst, np.abs(got - expected).max(), np.abs(got[-1] - tool).max())
    assert worst < 1e-9, f"max |MuJoCo - analytic FK| = {worst:.3e} m"


@pytest.mark.parametrize("task", ["grasp_reach", "gait_follow"])
def test_human_end_points_equal_analytic_fk(task, rng):
    heights = rng.uniform(1.5, 2.0, 5)
    worst = 0.0
    for h in heights:
        human = make_human(HumanConfig(height=float(h), mass=float(rng.uniform(50, 100))))
        model = build_scene(PRESETS["huo2025_baseline"], human, task)
        data = mujoco.MjData(model)
        chains = {}
        for side, s in SIDE_SUFFIX.items():
            chains["hand" + s] = human_arm_chain(human, side, include_trunk=True)
            chains["foot" + s] = human_leg_chain(human, side)
        for _ in range(20):
            _set_random_state(model, data, rng)
            R, t = _pelvis_pose(model, data)
            for site, chain in chains.items():
                theta = np.array([[data.qpos[model.joint("human/" + n).qposadr[0]] for n in chain.names]])
                jp = transform_points(joint_positions(chain, theta)[0, 0], R, t)
                got_end = data.site("human/site_" + site).xpos
                worst = max(worst, np.abs(got_end - jp[-1]).max())
                # the knee / elbow joint centres too
                mid = "knee" if site.startswith("foot") else "elbow"
                idx = 2 if mid == "knee" else 3 + 3
                got_mid = data.site("human/site_" + mid + site[-2:]).xpos
                worst = max(worst, np.abs(got_mid - jp[idx]).max())
    assert worst < 1e-9, f"max |MuJoCo - analytic FK| = {worst:.3e} m"


@pytest.mark.parametrize("task", list(TASKS))
def test_every_element_is_named_uniquely(task):
    model = build_scene(None, None, task)
    kinds = {
        "body": model.nbody, "joint": model.njnt, "actuator": model.nu, "site": model.nsite,
        "camera": model.ncam, "geom": model.ngeom, "light": model.nlight,
    }
    all_names = []
    for kind, n in kinds.items():
        names = [getattr(model, kind)(i).name for i in range(n)]
        if kind == "body":
            assert names[0] == "world"
            names = names[1:]
        assert all(names), f"unnamed {kind} in {task}"
        assert len(set(names)) == len(names), f"duplicate {kind} names in {task}"
        all_names += names
    assert len(set(all_names)) == len(all_names), "a name is shared across element types"
    assert set(CAMERAS) <= {model.camera(i).name for i in range(model.ncam)}


def test_srl_mass_is_the_sum_of_parts(rng):
    scene = make_scene("huo2025_optimal")
    assert scene.summary()["srl_mass_kg"] == pytest.approx(5.0, abs=1e-9)  # Huo Table II system mass
    assert make_scene("huo2025_optimal", task="gait_follow").summary()["srl_mass_kg"] == pytest.approx(4.95)
    for x in random_designs(rng, 10):
        d = SRLDesign.from_vector(x)
        for mode, task in TASK_OF_MODE.items():
            m = build_scene(d, HUMAN, task)
            srl = [i for i in range(m.nbody) if m.body(i).name.startswith("srl/")]
            total = sum(m.body_mass[i] for i in srl)
            parts = srl_parts(STRUCT, d, mode, "right")
            assert total == pytest.approx(sum(p.mass for p in parts), abs=1e-12)
            assert total == pytest.approx(srl_total_mass(STRUCT, d, mode), abs=1e-12)
            expected_links = 0.208 * sum(d.link_lengths)  # Table II: 20.8 g per 0.1 m of tube
            assert sum(p.mass for p in parts if p.name.startswith("tube")) == pytest.approx(expected_links)


def test_body_inertia_equals_parallel_axis_sum(rng):
    d = SRLDesign.from_vector(random_designs(rng, 1)[0])
    m = build_scene(d, HUMAN, "grasp_reach")
    props = body_mass_properties(srl_parts(STRUCT, d, "upper", "right"))
    for body, (mass, com, inertia) in props.items():
        b = m.body("srl/" + body)
        assert b.mass[0] == pytest.approx(mass)
        np.testing.assert_allclose(b.ipos, com, atol=1e-12)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, b.iquat)
        R = R.reshape(3, 3)
        np.testing.assert_allclose(R @ np.diag(b.inertia) @ R.T, inertia, atol=1e-10)


def test_actuator_limits():
    weak = make_human("hemiparetic_right")
    m = build_scene(None, weak, "grasp_reach")
    for name, j in weak.joints.items():
        a = m.actuator("human/" + name + "_motor")
        np.testing.assert_allclose(a.ctrlrange, [-j.torque_limits[0], j.torque_limits[1]])
        np.testing.assert_allclose(a.forcerange, a.ctrlrange)
        assert m.actuator_trnid[a.id, 0] == m.joint("human/" + name).id
    for i, jname in enumerate(STRUCT.joint_names):
        peak = STRUCT.joint_motor(i).peak_torque
        np.testing.assert_allclose(m.actuator("srl/" + jname + "_motor").ctrlrange, [-peak, peak])
    assert STRUCT.joint_motor(0).peak_torque == 108.0 and STRUCT.joint_motor(3).peak_torque == 24.8


def test_lower_mode_locks_q1_q4():
    m = build_scene(None, None, "sit_to_stand")
    names = {m.joint(i).name for i in range(m.njnt)}
    assert {"srl/q2", "srl/q3"} <= names and not {"srl/q1", "srl/q4"} & names
    assert m.nu == 21 + 2


def test_invalid_design_and_task():
    with pytest.raises(InvalidDesignError, match="l2"):
        build_scene([0.1, 0.9, 0.3, 0.2, 0.0])
    with pytest.raises(ValueError, match="did you mean 'sit_to_stand'"):
        build_scene(None, None, "sit_to_stnd")


def test_build_is_deterministic():
    a, b = make_scene("huo2025_baseline"), make_scene("huo2025_baseline")
    assert a.summary()["model_hash"] == b.summary()["model_hash"]
    c = make_scene("huo2025_optimal")
    assert c.summary()["model_hash"] != a.summary()["model_hash"]


def test_sit_to_stand_start_has_srl_foot_on_floor_and_no_penetration():
    scene = make_scene("huo2025_optimal", task="sit_to_stand")
    m, d = scene.model, mujoco.MjData(scene.model)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    ee = d.site("srl/site_ee").xpos
    heel = d.site("human/site_foot_r").xpos
    radius = scene.structure.end_effectors["rubber_foot"].contact_offset
    assert radius == 0.03 and ee[2] == pytest.approx(radius, abs=1e-9)
    assert ee[0] - heel[0] == pytest.approx(scene.design.c, abs=1e-9)
    assert min((d.contact[i].dist for i in range(d.ncon)), default=0.0) > -1e-6


@pytest.mark.parametrize("task", list(TASKS))
def test_passive_simulation_stays_finite(task):
    m = build_scene(None, None, task)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_step(m, d, nstep=500)
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def test_renders_every_camera():
    from srl_gym.rendering import render_cameras

    m = build_scene()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    images = render_cameras(m, d, CAMERAS, width=96, height=96)
    for cam, img in zip(CAMERAS, images):
        assert img.shape == (96, 96, 3) and img.dtype == np.uint8
        assert img.std() > 5.0, f"camera {cam} rendered a blank frame"
