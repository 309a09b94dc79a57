"""MjSpec builder of the treadmill gait scene (checked against mujoco 4.0.1).

Sagittal-plane walker on a treadmill: the human's pelvis, trunk, arms and head are one body (the HAT) held
upright by the treadmill harness - a slide along the walking direction driven at the belt speed (a belt
moving under a fixed pelvis is the same motion in the belt's frame) and a free vertical slide, so the legs
carry the body weight. Each leg is thigh, shank and foot (segments of `srl_gym.human`) on hinges about the
mediolateral axis with the anatomical signs of `configs/human/joints.yaml` (hip + = flexion, knee + =
flexion, ankle + = dorsiflexion), at its own lateral offset (so the centre of pressure has a mediolateral
trace between the feet). The feet are boxes heel to toe that touch the belt. The SRL in lower-limb mode
(q1, q4 locked; Huo §II-A-2b) walks beside the impaired side from its waist pivot, its rubber foot touching
the belt (Huo's mobile end contact, §V).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from srl_gym.design import SRLDesign
from srl_gym.human import SIDE_SUFFIX, SIDES, Human
from srl_gym.models._spec import (
    GEOM,
    HUMAN_CONAFFINITY,
    HUMAN_CONTYPE,
    WORLD_CONAFFINITY,
    WORLD_CONTYPE,
    add_room,
    add_visual_geom,
    new_spec,
    set_inertial,
)
from srl_gym.models.sts import HUMAN_RGBA, _add_srl, _lump
from srl_gym.robot import SRLStructure

LEG_DOFS = ("hip_flex", "knee_flex", "ankle_flex")
HAT_SEGMENTS = ("pelvis", "torso", "upper_arm_r", "forearm_r", "hand_r", "upper_arm_l", "forearm_l", "hand_l")


@dataclass(frozen=True)
class _Part:
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3 about the CoM


def leg_joint_names() -> tuple[str, ...]:
    """``human/hip_flex_r``, ..., ``human/ankle_flex_l`` (right leg first)."""
    return tuple(f"human/{j}{SIDE_SUFFIX[s]}" for s in SIDES for j in LEG_DOFS)


def build_gait_scene(human: Human, design: SRLDesign | None, structure: SRLStructure,
                     timestep: float = 0.002) -> mujoco.MjModel:
    """Compiled model; ``design=None`` gives the human alone (the unassisted reference). Joints ``human/tx``
    (harness slide, velocity actuator ``human/treadmill``), ``human/tz``, the six leg hinges of
    :func:`leg_joint_names` with motors ``<joint>_motor`` (+ ``srl/q2``, ``srl/q3`` and their motors). Geoms
    ``human/foot_r_geom``, ``human/foot_l_geom``, ``srl/foot_geom`` touch the ``floor`` (the belt)."""
    spec = new_spec("srl_gym_gait" + ("" if design else "_human"), timestep)
    wb = spec.worldbody
    add_room(spec, (0.0, 0.0), WORLD_CONTYPE, WORLD_CONAFFINITY, track_com=True, friction=[1.0, 0.005, 0.0001])
    segs = human.segments
    parts = [(_Part(segs[n].mass, segs[n].com, np.diag(segs[n].inertia)), human.segment_origin(n))
             for n in HAT_SEGMENTS]
    m_hat, c_hat, I_hat = _lump(parts, np.zeros(3))
    hat = wb.add_body(name="human/hat", pos=[0, 0, 0])
    hat.add_joint(name="human/tx", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], damping=0.0)
    hat.add_joint(name="human/tz", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], damping=0.0)
    set_inertial(hat, m_hat, c_hat, I_hat)
    top = human.landmarks["head_top"][2]
    add_visual_geom(hat, "human/trunk_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[0, 0, 0.05, 0, 0, top - 0.3],
                    size=[0.12, 0, 0], rgba=HUMAN_RGBA)
    add_visual_geom(hat, "human/head_geom", 0, 0, type=GEOM.mjGEOM_SPHERE, pos=[0, 0, top - 0.12],
                    size=[0.1, 0, 0], rgba=[0.85, 0.68, 0.55, 1.0])
    add_visual_geom(hat, "human/pelvis_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE,
                    fromto=[0, -0.5 * human.dims["hip_width"], 0, 0, 0.5 * human.dims["hip_width"], 0],
                    size=[0.06, 0, 0], rgba=HUMAN_RGBA)
    hat.add_site(name="human/hip", pos=[0, 0, 0], size=[0.02, 0, 0])
    hat.add_camera(name="side", pos=[0.2, -3.0, -0.1], xyaxes=[1, 0, 0, 0, 0, 1], fovy=45)
    pas = human.passive
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        parent = hat
        rgba = HUMAN_RGBA if side == "right" else [0.35, 0.45, 0.65, 1.0]
        for seg_name, dof in zip(("thigh", "shank", "foot"), LEG_DOFS):
            seg = segs[seg_name + s]
            body = parent.add_body(name=f"human/{seg_name}{s}", pos=np.asarray(seg.pos, float))
            joint = human.joints[dof + s]
            body.add_joint(name=f"human/{dof}{s}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=joint.axis,
                           range=joint.range, limited=mujoco.mjtLimited.mjLIMITED_TRUE, damping=pas.damping,
                           armature=pas.armature)
            set_inertial(body, seg.mass, seg.com, seg.inertia)
            if seg_name == "foot":
                heel, ah = human.dims["foot_heel"], human.dims["ankle_height"]
                add_visual_geom(body, f"human/foot{s}_geom", HUMAN_CONTYPE, HUMAN_CONAFFINITY, type=GEOM.mjGEOM_BOX,
                                pos=[0.5 * seg.length - heel, 0, -0.5 * ah],
                                size=[0.5 * seg.length, 0.5 * human.dims["foot_width"], 0.5 * ah],
                                rgba=[0.2, 0.2, 0.2, 1.0], friction=[1.0, 0.005, 0.0001])
            else:
                add_visual_geom(body, f"human/{seg_name}{s}_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE,
                                fromto=[0, 0, 0, 0, 0, -seg.length], size=[0.05 if seg_name == "thigh" else 0.04, 0, 0],
                                rgba=rgba)
            parent = body
    if design is not None:
        _add_srl(spec, hat, human, design, structure, lateral=True, foot_contact=True)
    tread = spec.add_actuator(name="human/treadmill", target="human/tx", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    tread.set_to_velocity(kv=20000.0)
    for name in leg_joint_names():
        a = spec.add_actuator(name=name + "_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrlrange = [-2000.0, 2000.0]  # the strength limits are applied per leg in the env
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    return spec.compile()
