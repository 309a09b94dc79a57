"""The torque-driven human in MjSpec: segments from :mod:`srl_gym.human`, hinge joints with motors
limited by the human's strength (MVC torque x strength factor of the side, per direction)."""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from srl_gym.human import SIDE_SUFFIX, SIDES, Human
from srl_gym.models._spec import GEOM, HUMAN_CONAFFINITY, HUMAN_CONTYPE, add_visual_geom, set_inertial

PREFIX = "human/"
SKIN = np.array([0.85, 0.68, 0.55, 1.0])
CLOTH = np.array([0.25, 0.35, 0.55, 1.0])
#: Tissue density used only to size the capsules drawn for limb segments [kg/m^3].
_TISSUE_DENSITY = 1000.0

RootType = Literal["fixed", "free"]


def _limb_radius(mass: float, length: float) -> float:
    """Radius of a cylinder of tissue density with the segment's mass and length (drawing/contact only)."""
    return float(np.sqrt(mass / (_TISSUE_DENSITY * np.pi * length)))


def add_human(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    human: Human,
    pelvis_pos: np.ndarray,
    root: RootType = "free",
) -> mujoco.MjsBody:
    """Add the human under ``parent`` with its pelvis origin at ``pelvis_pos``; returns the pelvis body.

    ``root="free"`` gives the pelvis a free joint (gait, sit-to-stand); ``"fixed"`` welds it to the
    world (standing grasp tasks, the paper's subjects keep the lower body still).
    """
    segs = human.segments
    bodies: dict[str, mujoco.MjsBody] = {}
    for name, seg in segs.items():  # insertion order: parents before children
        mj_parent = parent if seg.parent is None else bodies[seg.parent]
        pos = pelvis_pos if seg.parent is None else seg.pos
        b = mj_parent.add_body(name=PREFIX + name, pos=np.asarray(pos, float))
        set_inertial(b, seg.mass, seg.com, seg.inertia)
        bodies[name] = b
    pelvis = bodies["pelvis"]
    if root == "free":
        pelvis.add_freejoint(name=PREFIX + "root")
    elif root != "fixed":
        raise ValueError(f"human root must be 'free' or 'fixed', got {root!r}")

    _add_geoms(bodies, human)
    _add_sites(bodies, human)

    # Joints and their strength-limited motors, in the order of the joint table.
    passive = human.passive
    for jname, j in human.joints.items():
        body = bodies[j.segment]
        body.add_joint(
            name=PREFIX + jname, type=mujoco.mjtJoint.mjJNT_HINGE, axis=j.axis, pos=[0, 0, 0],
            range=j.range, limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            damping=passive.damping, armature=passive.armature,
        )
        act = spec.add_actuator(name=PREFIX + jname + "_motor", target=PREFIX + jname,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        lo, hi = -float(j.torque_limits[0]), float(j.torque_limits[1])
        act.ctrlrange = [lo, hi]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [lo, hi]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    return pelvis


def _add_geoms(bodies: dict[str, mujoco.MjsBody], human: Human) -> None:
    segs, dims = human.segments, human.dims
    ct, ca = HUMAN_CONTYPE, HUMAN_CONAFFINITY
    pl = segs["pelvis"].length
    add_visual_geom(bodies["pelvis"], PREFIX + "pelvis_geom", ct, ca, type=GEOM.mjGEOM_ELLIPSOID,
                    pos=[0, 0, 0.5 * pl],
                    size=[0.5 * dims["trunk_depth"], 0.5 * dims["hip_width"], 0.5 * pl + 0.03], rgba=CLOTH)
    torso = segs["torso"]
    shoulder_z = human.landmarks["shoulder_r"][2] - human.landmarks["lumbar"][2]
    head_r = 0.06 * human.height
    add_visual_geom(bodies["torso"], PREFIX + "chest_geom", ct, ca, type=GEOM.mjGEOM_ELLIPSOID,
                    pos=[0, 0, 0.5 * shoulder_z],
                    size=[0.5 * dims["trunk_depth"], 0.4 * dims["shoulder_width"], 0.5 * shoulder_z + 0.02],
                    rgba=CLOTH)
    add_visual_geom(bodies["torso"], PREFIX + "head_geom", ct, ca, type=GEOM.mjGEOM_SPHERE,
                    pos=[0, 0, torso.length - head_r], size=[head_r, 0, 0], rgba=SKIN)
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        for limb in ("upper_arm", "forearm", "hand", "thigh", "shank"):
            seg = segs[limb + s]
            r = _limb_radius(seg.mass, seg.length)
            if limb == "hand":
                r = min(r, 0.025)
            add_visual_geom(bodies[limb + s], PREFIX + limb + s + "_geom", ct, ca, type=GEOM.mjGEOM_CAPSULE,
                            fromto=[0, 0, -r * 0.5, 0, 0, -seg.length + r], size=[r, 0, 0],
                            rgba=SKIN if limb in ("forearm", "hand") else CLOTH)
        foot = segs["foot" + s]
        heel, ah = dims["foot_heel"], dims["ankle_height"]
        add_visual_geom(bodies["foot" + s], PREFIX + "foot" + s + "_geom", ct, ca, type=GEOM.mjGEOM_BOX,
                        pos=[0.5 * foot.length - heel, 0, -0.5 * ah],
                        size=[0.5 * foot.length, 0.5 * dims["foot_width"], 0.5 * ah],
                        rgba=[0.2, 0.2, 0.2, 1.0], friction=[1.0, 0.005, 0.0001])


def _add_sites(bodies: dict[str, mujoco.MjsBody], human: Human) -> None:
    """Named sites at every joint centre and at the hand/foot end points (for FK tests and metrics)."""
    def site(body: str, name: str, pos) -> None:
        bodies[body].add_site(name=PREFIX + "site_" + name, pos=np.asarray(pos, float), size=[0.015, 0, 0],
                              rgba=[1, 0.2, 0.2, 0.6], group=3)

    site("torso", "lumbar", [0, 0, 0])
    lm = human.landmarks
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        site("upper_arm" + s, "shoulder" + s, [0, 0, 0])
        site("forearm" + s, "elbow" + s, [0, 0, 0])
        site("hand" + s, "wrist" + s, [0, 0, 0])
        site("hand" + s, "hand" + s, lm["hand" + s] - human.segment_origin("hand" + s))
        site("thigh" + s, "hip" + s, [0, 0, 0])
        site("shank" + s, "knee" + s, [0, 0, 0])
        site("foot" + s, "ankle" + s, [0, 0, 0])
        for mark in ("foot", "toe", "heel"):
            site("foot" + s, mark + s, lm[mark + s] - human.segment_origin("foot" + s))
