"""MjSpec builder of Parietti & Asada's (2014) planar bracing setting (sagittal x-z plane).

Half of the human-machine system (Parietti §III-A): the foot fixed to the floor, a shank and a thigh
(hinges at the ankle and the knee), the torso with the SRL base (hinge at the hip, CoM d_w from it),
and one SRL arm hanging from the hip: shoulder, elbow and wrist hinges, a hand that can be welded to a
contact point of the environment profile. All hinges turn about -y, so positive angles are
counter-clockwise in the (x, z) plane as in Parietti Fig. 3, and every body's zero pose points along +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from srl_gym.models._spec import (
    GEOM,
    WORLD_CONAFFINITY,
    WORLD_CONTYPE,
    add_room,
    add_visual_geom,
    new_spec,
    set_inertial,
)
from srl_gym.statics.bracing import ParietiModel

AXIS = [0.0, -1.0, 0.0]
LIGHT_LINK_KG = 0.05  # the paper's links are massless; a small mass keeps the dynamics regular


@dataclass(frozen=True)
class Segment2D:
    """A straight piece of the environment profile (floor, wall, beam) in the x-z plane [m]."""

    name: str
    p0: tuple[float, float]
    p1: tuple[float, float]


def profile_segments(kind: str, wall_x: float = 0.7, beam_z: float = 1.05) -> list[Segment2D]:
    """The environment profiles of the bracing task: ``floor``, or ``aircraft`` (floor, a hull wall in
    front, an overhead beam behind, after Parietti Fig. 5)."""
    floor = Segment2D("floor", (-1.5, 0.0), (1.5, 0.0))
    if kind == "floor":
        return [floor]
    if kind == "aircraft":
        return [floor, Segment2D("wall", (wall_x, 0.0), (wall_x, 1.4)),
                Segment2D("beam", (-0.9, beam_z), (-0.2, beam_z))]
    raise ValueError(f"profile must be 'floor' or 'aircraft', got {kind!r}")


def build_bracing_scene(pm: ParietiModel, segments: list[Segment2D]) -> mujoco.MjModel:
    """Compiled planar model; joint names ``human/ankle|knee|hip``, ``srl/shoulder|elbow|wrist``,
    equality ``srl/brace`` (hand welded to the world, inactive until a contact is chosen)."""
    spec = new_spec("srl_gym_bracing", 0.002)
    wb = spec.worldbody
    add_room(spec, (3.0, 3.0), floor_z=-0.01)  # drawn only: the profile's segments are the contact surfaces
    for s in segments:
        (x0, z0), (x1, z1) = s.p0, s.p1
        c = [(x0 + x1) / 2, 0.0, (z0 + z1) / 2]
        length = float(np.hypot(x1 - x0, z1 - z0))
        ang = np.arctan2(z1 - z0, x1 - x0)
        quat = [np.cos(-ang / 2), 0.0, np.sin(-ang / 2), 0.0]  # about +y by -ang: +x -> the segment direction
        add_visual_geom(wb, f"profile/{s.name}", WORLD_CONTYPE, WORLD_CONAFFINITY, type=GEOM.mjGEOM_BOX, pos=c,
                        quat=quat, size=[length / 2, 0.3, 0.01], rgba=[0.6, 0.6, 0.65, 1.0])
    l1h, l2h = pm.human_links
    l1r, l2r = pm.srl_links
    human_rgba, srl_rgba = [0.25, 0.35, 0.55, 1], [0.1, 0.1, 0.1, 1]

    def link(parent, name, joint, pos, length, radius, rgba, damping, mass=LIGHT_LINK_KG, com=None):
        b = parent.add_body(name=name, pos=pos)
        b.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=AXIS, damping=damping)
        set_inertial(b, mass, [length / 2, 0, 0] if com is None else com,
                     [1e-4, 1e-3, 1e-3] if mass == LIGHT_LINK_KG else [0.5, 0.5, 0.1])
        if length > 0:
            add_visual_geom(b, name + "_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[0, 0, 0, length, 0, 0],
                            size=[radius, 0, 0], rgba=rgba)
        return b

    shank = link(wb, "human/shank", "human/ankle", [0, 0, 0], l1h, 0.04, human_rgba, 1.0)
    thigh = link(shank, "human/thigh", "human/knee", [l1h, 0, 0], l2h, 0.05, human_rgba, 1.0)
    m_torso = pm.mass_total - 5 * LIGHT_LINK_KG  # shank, thigh and the three SRL bodies are light
    torso = link(thigh, "human/torso", "human/hip", [l2h, 0, 0], 0.55, 0.09, human_rgba, 1.0, m_torso,
                 [pm.d_w, 0, 0])
    torso.add_site(name="human/site_hip", pos=[0, 0, 0], size=[0.02, 0, 0])
    torso.add_site(name="human/site_com", pos=[pm.d_w, 0, 0], size=[0.02, 0, 0], rgba=[1, 0, 0, 1])
    upper = link(torso, "srl/upper", "srl/shoulder", [0, -0.12, 0], l2r, 0.02, srl_rgba, 0.5)
    lower = link(upper, "srl/lower", "srl/elbow", [l2r, 0, 0], l1r, 0.02, srl_rgba, 0.5)
    hand = link(lower, "srl/hand", "srl/wrist", [l1r, 0, 0], 0.0, 0.0, srl_rgba, 0.5, com=[0, 0, 0])
    add_visual_geom(hand, "srl/hand_geom", 0, 0, type=GEOM.mjGEOM_SPHERE, size=[0.03, 0, 0],
                    rgba=[0.8, 0.1, 0.1, 1])
    hand.add_site(name="srl/site_hand", pos=[0, 0, 0], size=[0.02, 0, 0])
    eq = spec.add_equality(name="srl/brace", type=mujoco.mjtEq.mjEQ_WELD, name1="srl/hand",
                           objtype=mujoco.mjtObj.mjOBJ_BODY)
    eq.active = False
    eq.solref = [0.005, 1.0]  # a stiff grip (the no-slip electromagnet of Parietti §III-A)
    for name, lim in (("human/ankle", 500.0), ("human/knee", 500.0), ("human/hip", 500.0),
                      ("srl/wrist", pm.srl_tau_max[0]), ("srl/elbow", pm.srl_tau_max[1]),
                      ("srl/shoulder", pm.srl_tau_max[2])):
        a = spec.add_actuator(name=name + "_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrlrange = [-lim, lim]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    wb.add_camera(name="side", pos=[0.0, -3.0, 0.7], xyaxes=[1, 0, 0, 0, 0, 1], fovy=45)
    return spec.compile()
