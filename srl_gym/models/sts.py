"""MjSpec builder of the sagittal sit-to-stand scene (checked against mujoco 4.0.1).

The human is Huo's triple inverted pendulum (§II-B-2; `srl_gym.human_motion.TriplePendulum`): both feet on the
floor (the ankle hinge fixed above the origin), a shin (both shanks and feet), a thigh (both thighs) and the
HAT, hinges about the mediolateral axis with the anatomical signs (ankle + = dorsiflexion, knee + = flexion,
hip + = flexion). The thighs rest on a chair seat (a contact). The SRL in lower-limb mode (q1, q4 locked,
Huo §II-A-2b) hangs from its waist pivot on the HAT: q2 (hip), q3 (knee) and the rubber foot, whose end
can be pinned to the floor (the paper's base plate). Masses and inertias of the SRL from
`srl_gym.robot.srl_parts` (Table II motors, carbon tubes); the harness and link 1 ride on the HAT.
"""

from __future__ import annotations

import mujoco
import numpy as np

from srl_gym.design import SRLDesign
from srl_gym.human import Human
from srl_gym.human_motion import TriplePendulum
from srl_gym.kinematics import srl_chain
from srl_gym.models._spec import (
    GEOM,
    HUMAN_CONAFFINITY,
    HUMAN_CONTYPE,
    SRL_CONAFFINITY,
    SRL_CONTYPE,
    WORLD_CONAFFINITY,
    WORLD_CONTYPE,
    add_room,
    add_visual_geom,
    new_spec,
    set_inertial,
)
from srl_gym.robot import SRLStructure, srl_parts

THIGH_RADIUS = 0.07  # drawn / seat-contact radius of the lumped thighs [m]
#: Joint ranges of the lumped sagittal human [deg]: knee as joints.yaml; the ankle to 30 deg dorsiflexion and
#: the hip to 145 deg flexion because the lumped HAT (pelvis + trunk) leans with the pelvis in STS.
JOINT_RANGES_DEG = {"human/ankle": (-50.0, 30.0), "human/knee": (0.0, 135.0), "human/hip": (-30.0, 145.0)}
HUMAN_RGBA, SRL_RGBA = [0.25, 0.35, 0.55, 1.0], [0.12, 0.12, 0.12, 1.0]
SRL_JOINT_RGBA = [0.75, 0.15, 0.1, 1.0]


def _rod_inertia(mass: float, length: float) -> np.ndarray:
    i = mass * length**2 / 12.0 + 1e-4
    return np.array([i, i, 1e-3 * mass + 1e-5])


def _lump(parts, origin: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, CoM and inertia (about the CoM) of parts given with their body origins, relative to ``origin``."""
    m = sum(p.mass for p, _ in parts)
    com = sum(p.mass * (o + p.com - origin) for p, o in parts) / m
    I = np.zeros((3, 3))
    for p, o in parts:
        r = o + p.com - origin - com
        I += p.inertia + p.mass * ((r @ r) * np.eye(3) - np.outer(r, r))
    return m, com, I


def sts_pendulum(human: Human, structure: SRLStructure) -> TriplePendulum:
    mount = structure.mount_position(human)
    return TriplePendulum.from_human(human, mount[[0, 2]])


def build_sts_scene(human: Human, design: SRLDesign | None, structure: SRLStructure, chair_height: float,
                    seat_front: float, timestep: float = 0.002) -> mujoco.MjModel:
    """Compiled model; ``design=None`` gives the human alone (the unassisted reference). Joints ``human/ankle``,
    ``human/knee``, ``human/hip`` (+ ``srl/q2``, ``srl/q3``), motors ``<joint>_motor``, equality ``srl/brace``
    (the SRL foot pinned to the floor, inactive until a contact is chosen). The seat (top at ``chair_height``)
    ends ``seat_front`` [m] in x: under the buttocks, not the knees."""
    pend = sts_pendulum(human, structure)
    spec = new_spec("srl_gym_sit_to_stand" + ("" if design else "_human"), timestep)
    wb = spec.worldbody
    add_room(spec, (3.0, 3.0), WORLD_CONTYPE, WORLD_CONAFFINITY)
    depth = 0.42
    seat_x = seat_front - 0.5 * depth
    add_visual_geom(wb, "chair_seat", WORLD_CONTYPE, WORLD_CONAFFINITY, type=GEOM.mjGEOM_BOX,
                    pos=[seat_x, 0, chair_height - 0.02], size=[0.5 * depth, 0.25, 0.02], rgba=[0.55, 0.4, 0.25, 1])
    add_visual_geom(wb, "chair_base", 0, 0, type=GEOM.mjGEOM_BOX, pos=[seat_x - 0.1, 0, 0.5 * (chair_height - 0.04)],
                    size=[0.2, 0.2, 0.5 * (chair_height - 0.04)], rgba=[0.45, 0.32, 0.2, 1])
    # feet: drawn on the floor, the ankle hinge above the origin
    heel, toe = human.dims["foot_heel"], human.segments["foot_r"].length - human.dims["foot_heel"]
    add_visual_geom(wb, "human/feet", 0, 0, type=GEOM.mjGEOM_BOX, pos=[0.5 * (toe - heel), 0, 0.5 * pend.ankle_height],
                    size=[0.5 * (toe + heel), 0.08, 0.5 * pend.ankle_height], rgba=HUMAN_RGBA)
    pas = human.passive

    def segment(parent, name, joint, pos, axis, length, mass, com, radius, contype=0):
        b = parent.add_body(name=name, pos=pos)
        b.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis, damping=pas.damping,
                    armature=pas.armature, range=np.deg2rad(JOINT_RANGES_DEG[joint]).tolist(),
                    limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        set_inertial(b, mass, [0, 0, com], _rod_inertia(mass, length))
        add_visual_geom(b, name + "_geom", contype, HUMAN_CONAFFINITY if contype else 0, type=GEOM.mjGEOM_CAPSULE,
                        fromto=[0, 0, 0, 0, 0, length], size=[radius, 0, 0], rgba=HUMAN_RGBA)
        return b

    shin = segment(wb, "human/shin", "human/ankle", [0, 0, pend.ankle_height], [0, 1, 0], pend.shank_length,
                   pend.m_shin, pend.shin_com, 0.05)
    thigh = segment(shin, "human/thigh", "human/knee", [0, 0, pend.shank_length], [0, -1, 0], pend.thigh_length,
                    pend.m_thigh, pend.thigh_com, THIGH_RADIUS, contype=HUMAN_CONTYPE)
    hat_len = human.landmarks["head_top"][2]
    hat = segment(thigh, "human/hat", "human/hip", [0, 0, pend.thigh_length], [0, 1, 0], hat_len, pend.m_hat,
                  pend.hat_com, 0.12)
    hat.add_site(name="human/hip", pos=[0, 0, 0], size=[0.02, 0, 0])
    if design is not None:
        _add_srl(spec, hat, human, design, structure)
    for name in ("human/ankle", "human/knee", "human/hip"):
        a = spec.add_actuator(name=name + "_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrlrange = [-2000.0, 2000.0]  # the strength limits are applied per leg in the env (split_sides)
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    wb.add_camera(name="side", pos=[0.0, -3.2, 0.9], xyaxes=[1, 0, 0, 0, 0, 1], fovy=40)
    return spec.compile()


def _add_srl(spec, hat, human: Human, design: SRLDesign, structure: SRLStructure, lateral: bool = False,
             foot_contact: bool = False) -> None:
    """The lower-limb-mode SRL on ``hat`` (a body whose frame is the pelvis frame). ``lateral`` keeps the mount's
    side offset (gait: the leg walks beside the human's); otherwise it is drawn in the sagittal plane (y = 0).
    ``foot_contact`` lets the rubber foot touch the floor (gait); in STS it is pinned instead."""
    side = human.config.impaired_side
    chain = srl_chain(design, structure, human, "lower", side)
    pivot = structure.mount_position(human, side)
    j2, j3, tool = chain.point[0, 0], chain.point[0, 1], chain.tool[0]
    l = design.to_vector()[:4]
    origin = {"base": pivot, "link1": pivot, "link2": j2, "link3": j3, "link4": j3 + np.array([0, 0, -l[2]]),
              "end_effector": tool}
    parts = srl_parts(structure, design, "lower", side)
    groups = {"hat": ("base", "link1"), "upper": ("link2",), "lower": ("link3", "link4", "end_effector")}

    def xz(v):
        return [float(v[0]), float(v[1]) if lateral else 0.0, float(v[2])]

    # the sagittal models put the SRL's dynamics in the human's plane; its drawing sits beside the body (towards
    # the side camera, where the mount is), so it is not hidden inside the thigh. Drawing only: no mass, no contact.
    dy = 0.0 if lateral else -float(abs(pivot[1])) - 0.05

    def drawn(points):
        return [float(v) + (dy if i % 3 == 1 else 0.0) for i, v in enumerate(points)]

    m_u, c_u, I_u = _lump([(p, origin[p.body]) for p in parts if p.body in groups["upper"]], j2)
    m_l, c_l, I_l = _lump([(p, origin[p.body]) for p in parts if p.body in groups["lower"]], j3)
    m_h, c_h, I_h = _lump([(p, origin[p.body]) for p in parts if p.body in groups["hat"]], np.zeros(3))
    harness = hat.add_body(name="srl/harness", pos=[0, 0, 0])
    set_inertial(harness, m_h, xz(c_h), I_h)
    add_visual_geom(harness, "srl/harness_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE,
                    fromto=drawn([*xz(pivot), *xz(j2)]), size=[0.03, 0, 0], rgba=SRL_RGBA)
    upper = hat.add_body(name="srl/upper", pos=xz(j2))

    def rel(v):  # offsets between the joints lie in the sagittal plane
        return [float(v[0]), 0.0, float(v[2])]

    upper.add_joint(name="srl/q2", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, -1, 0], damping=0.1, armature=0.01)
    set_inertial(upper, m_u, rel(c_u), I_u)
    add_visual_geom(upper, "srl/upper_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=drawn([0, 0, 0, *rel(j3 - j2)]),
                    size=[0.025, 0, 0], rgba=SRL_RGBA)
    add_visual_geom(upper, "srl/q2_drawn", 0, 0, type=GEOM.mjGEOM_SPHERE, pos=drawn([0, 0, 0]), size=[0.04, 0, 0],
                    rgba=SRL_JOINT_RGBA)
    lower = upper.add_body(name="srl/lower", pos=rel(j3 - j2))
    lower.add_joint(name="srl/q3", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, -1, 0], damping=0.1, armature=0.005)
    set_inertial(lower, m_l, rel(c_l), I_l)
    add_visual_geom(lower, "srl/lower_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=drawn([0, 0, 0, *rel(tool - j3)]),
                    size=[0.025, 0, 0], rgba=SRL_RGBA)
    add_visual_geom(lower, "srl/q3_drawn", 0, 0, type=GEOM.mjGEOM_SPHERE, pos=drawn([0, 0, 0]), size=[0.035, 0, 0],
                    rgba=SRL_JOINT_RGBA)
    ee = structure.end_effectors[structure.mode("lower").end_effector]
    ct, ca = (SRL_CONTYPE, SRL_CONAFFINITY) if foot_contact else (0, 0)
    add_visual_geom(lower, "srl/foot_geom", ct, ca, type=GEOM.mjGEOM_SPHERE, pos=rel(tool - j3),
                    size=[ee.contact_offset, 0, 0], rgba=[0.8, 0.1, 0.1, 1], friction=[ee.friction, 0.005, 0.0001])
    if dy:
        add_visual_geom(lower, "srl/foot_drawn", 0, 0, type=GEOM.mjGEOM_SPHERE, pos=drawn(rel(tool - j3)),
                        size=[ee.contact_offset, 0, 0], rgba=[0.8, 0.1, 0.1, 1])
    lower.add_site(name="srl/foot", pos=rel(tool - j3), size=[0.015, 0, 0])
    # the rubber foot on its base plate: a pin (no slip, free to roll). A weld would also fix the lower
    # link's angle and leave the braced human-SRL chain 2 DoF, too few for the 3-DoF STS motion.
    eq = spec.add_equality(name="srl/brace", type=mujoco.mjtEq.mjEQ_CONNECT, name1="srl/lower",
                           objtype=mujoco.mjtObj.mjOBJ_BODY)
    eq.active = False
    eq.solref = [0.005, 1.0]
    eq.data = [*rel(tool - j3), 0.0, 0.0, 0.0] + [0.0] * (len(eq.data) - 6)
    for name, motor in (("srl/q2", structure.joint_motor(1)), ("srl/q3", structure.joint_motor(2))):
        a = spec.add_actuator(name=name + "_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrlrange = [-motor.peak_torque, motor.peak_torque]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
