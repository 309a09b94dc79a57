"""The SRL in MjSpec: harness on the pelvis, four joint modules, carbon links sized by the design,
the mode's end effector, torque motors limited to the motors' peak torque (Huo Table II)."""

from __future__ import annotations

import mujoco
import numpy as np

from srl_gym.design import SRLDesign
from srl_gym.human import Human, Side
from srl_gym.models._spec import (
    GEOM,
    SRL_CONAFFINITY,
    SRL_CONTYPE,
    add_visual_geom,
    quat_axis_angle,
    set_inertial,
)
from srl_gym.robot import Mode, SRLStructure, body_mass_properties, srl_parts

PREFIX = "srl/"
MOTOR_RGBA = {"mintasca_pr60_100_80": [0.15, 0.15, 0.18, 1.0], "tmotor_ak70_10": [0.55, 0.1, 0.1, 1.0]}
TUBE_RGBA = [0.1, 0.1, 0.1, 1.0]
#: Adhesion force of the pneumatic soft gripper at full pressure [N] (assumption: holds the paper's
#: objects, a cup or an orange of 0.1-0.3 kg, with a wide margin; Huo gives ~150 kPa, no force).
GRIPPER_ADHESION_N = 30.0
#: Distance from which the soft gripper's adhesion takes hold [m] (assumption).
GRIPPER_REACH_M = 0.01


def add_srl(
    spec: mujoco.MjSpec,
    pelvis: mujoco.MjsBody,
    design: SRLDesign,
    structure: SRLStructure,
    human: Human,
    mode: Mode,
    side: Side | None = None,
) -> mujoco.MjsBody:
    """Attach the SRL to ``pelvis`` at the mount pivot; returns the harness body ``srl/base``.

    Bodies ``srl/link{i}`` have their origin on joint q_i; at the zero configuration all links hang
    along -z, so the body offsets are (0, 0, -l_{i-1}). Locked joints of ``mode`` are not created:
    their body is rotated by the locked angle instead (rigid, exactly as the kinematic chain).
    """
    side = side or human.config.impaired_side
    axes = structure.axes(side)
    locked = structure.locked(mode)
    props = body_mass_properties(srl_parts(structure, design, mode, side))
    ct, ca = SRL_CONTYPE, SRL_CONAFFINITY

    base = pelvis.add_body(name=PREFIX + "base", pos=structure.mount_position(human, side))
    set_inertial(base, *props["base"])
    add_visual_geom(base, PREFIX + "harness", 0, 0, type=GEOM.mjGEOM_BOX,
                    size=0.5 * np.asarray(structure.base.size), rgba=[0.3, 0.3, 0.3, 1.0])

    ee = structure.end_effectors[structure.mode(mode).end_effector]
    parent, offset = base, np.zeros(3)
    tube_r = 0.5 * structure.link_tube.outer_diameter
    for i, (jspec, length) in enumerate(zip(structure.joints, design.link_lengths)):
        name = jspec.name
        body = parent.add_body(name=PREFIX + f"link{i + 1}", pos=offset)
        if i in locked:
            body.quat = quat_axis_angle(axes[i], locked[i])
        set_inertial(body, *props[f"link{i + 1}"])
        motor = structure.joint_motor(i)
        if i not in locked:
            lo, hi = np.deg2rad(jspec.range_deg)
            body.add_joint(name=PREFIX + name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axes[i], pos=[0, 0, 0],
                           range=[lo, hi], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                           damping=motor.damping, armature=motor.armature)
            act = spec.add_actuator(name=PREFIX + name + "_motor", target=PREFIX + name,
                                    trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_motor()
            act.ctrlrange = [-motor.peak_torque, motor.peak_torque]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-motor.peak_torque, motor.peak_torque]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        half = 0.5 * motor.length
        add_visual_geom(body, PREFIX + f"motor{i + 1}", 0, 0, type=GEOM.mjGEOM_CYLINDER,
                        fromto=np.concatenate([-half * axes[i], half * axes[i]]), size=[0.5 * motor.diameter, 0, 0],
                        rgba=MOTOR_RGBA.get(jspec.motor, [0.3, 0.3, 0.3, 1.0]))
        add_visual_geom(body, PREFIX + f"tube{i + 1}", ct, ca, type=GEOM.mjGEOM_CAPSULE,
                        fromto=[0, 0, -min(half, 0.5 * length), 0, 0, -length + (ee.tube_inset if i == 3 else 0.0)],
                        size=[tube_r, 0, 0], rgba=TUBE_RGBA)
        body.add_site(name=PREFIX + f"site_{name}", pos=[0, 0, 0], size=[0.012, 0, 0], rgba=[0.1, 0.8, 0.1, 0.8],
                      group=3)
        parent, offset = body, np.array([0.0, 0.0, -length])

    # End effector: its own body fixed on the tool point (the gripper's tip / the sphere's centre), so
    # that an adhesion actuator can act on its contacts alone.
    l4 = design.link_lengths[3]
    ee_name = structure.mode(mode).end_effector
    eb = parent.add_body(name=PREFIX + "end_effector", pos=[0, 0, -l4])
    set_inertial(eb, *props["end_effector"])
    if ee.shape == "box":
        g = add_visual_geom(eb, PREFIX + ee_name, ct, ca, type=GEOM.mjGEOM_BOX, pos=[0, 0, 0.5 * ee.size[2]],
                            size=0.5 * np.asarray(ee.size), rgba=[0.9, 0.9, 0.85, 1.0],
                            friction=[ee.friction, 0.02, 0.001])
        g.condim = 4
        # the soft fingers conform to the object: adhesion acts from 1 cm away (MuJoCo: contacts inside
        # margin - gap exert no collision force, adhesion acts on every contact in the margin)
        g.margin = GRIPPER_REACH_M
        g.gap = GRIPPER_REACH_M
        act = spec.add_actuator(name=PREFIX + "gripper_pressure", target=PREFIX + "end_effector",
                                trntype=mujoco.mjtTrn.mjTRN_BODY)
        act.set_to_adhesion(GRIPPER_ADHESION_N)
        act.ctrlrange = [0.0, 1.0]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    else:
        add_visual_geom(eb, PREFIX + ee_name, ct, ca, type=GEOM.mjGEOM_SPHERE, pos=[0, 0, 0],
                        size=[ee.size[0], 0, 0], rgba=[0.1, 0.1, 0.1, 1.0], friction=[ee.friction, 0.02, 0.001])
    eb.add_site(name=PREFIX + "site_ee", pos=[0, 0, 0], size=[0.015, 0, 0], rgba=[0.1, 0.3, 1.0, 0.9], group=3)
    return base
