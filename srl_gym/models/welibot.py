"""MjSpec builder of WELiBot (Jiang et al. 2025) with a seated human's arm in its cuff (checked against
mujoco 4.0.1).

The arc rail is fixed to the world with its centre O at ``RAIL_CENTRE``; the sliders are hinges about the
vertical axis through O limited to the rail's arc. Limb 1 (slider 1 -> A_1 -> B_1 -> C_1 -> end effector E)
is the kinematic tree that carries E; limb 2 (slider 2 -> vertical hinge at A_2 -> A_2, B_2, C_2) ends in a
body welded to E, closing the 4R-5R loop. Motors drive the three active joints. A human arm (shoulder
flexion, abduction and rotation, elbow flexion; hand rigid with the forearm) hangs from a fixed shoulder
beside the rail and its forearm is held in the cuff at P by a ball connection (the cuff's two passive
hinges plus the forearm's slip in the cuff, paper §5). Collisions are off (the paper neglects interference).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from srl_gym.devices.welibot import WELiBot
from srl_gym.human import SIDE_SUFFIX, Human
from srl_gym.models._spec import GEOM, add_room, add_visual_geom, new_spec, quat_axis_angle, set_inertial

RAIL_CENTRE = np.array([0.0, 0.0, 0.80])  # the rail plane at table height for a seated user [m]
HINGE = [0.0, -1.0, 0.0]  # local axis of the in-plane limb hinges: + turns the link's +x towards +z
ACTIVE = ("welibot/slider1", "welibot/A1", "welibot/slider2")
ARM_JOINTS = ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow_flex")
METAL, RAIL, CUFF = [0.7, 0.72, 0.75, 1], [0.3, 0.3, 0.32, 1], [0.9, 0.5, 0.1, 1]
#: Mass and inertia of a joint housing without a link (the vertical hinge at A_2, the tip of limb 2): light but
#: not negligible, so MuJoCo's constraint regularisation (scaled by the bodies' inverse inertias) keeps the
#: loop-closing weld stiff (with 1e-3 kg the weld drifted by 0.06 rad under gravity).
JOINT_HOUSING_KG, JOINT_HOUSING_INERTIA = 0.03, 2e-5
SKIN, CLOTH = [0.85, 0.68, 0.55, 1], [0.25, 0.35, 0.55, 1]


@dataclass(frozen=True)
class ArmPlacement:
    """Where the human sits: facing +Y of the rail frame with the trunk axis through O (the rail goes around
    the trunk); the assisted arm's shoulder ``shoulder_height`` above the rail plane; the cuff holds the
    forearm at ``cuff_fraction`` of its length from the elbow."""

    side: str = "right"
    shoulder_height: float = 0.32
    shoulder_forward: float = 0.0
    cuff_fraction: float = 0.7

    def shoulder(self, human: Human) -> np.ndarray:
        """Shoulder joint centre in the rail frame O-XYZ [m]."""
        half = 0.5 * human.dims["shoulder_width"]
        x = half if self.side == "right" else -half
        return np.array([x, self.shoulder_forward, self.shoulder_height])


#: Rotation of the human's frame (x forward, y left) to the rail frame (the human faces +Y).
HUMAN_TO_RAIL = quat_axis_angle([0, 0, 1], np.pi / 2)


def _link(parent, name, pos, length, mass, radius=0.008, rgba=METAL, joint=None, axis=HINGE, rng=None,
          damping=0.02, armature=0.0, quat=None):
    b = parent.add_body(name=name, pos=list(pos), **({"quat": list(quat)} if quat is not None else {}))
    if joint is not None:
        kw = {}
        if rng is not None:
            kw = dict(range=list(rng), limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        b.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), damping=damping,
                    armature=armature, **kw)
    if length > 0:
        transverse = (3 * radius**2 + length**2) / 12  # solid cylinder
        set_inertial(b, mass, [length / 2, 0, 0], mass * np.array([radius**2 / 2, transverse, transverse]))
    else:  # a joint housing: the paper's massless joints would make the closed loop's constraints ill-conditioned
        set_inertial(b, JOINT_HOUSING_KG, [0, 0, 0], np.full(3, JOINT_HOUSING_INERTIA))
    if length > 0:
        add_visual_geom(b, name + "_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[0, 0, 0, length, 0, 0],
                        size=[radius, 0, 0], rgba=rgba)
    return b


def add_welibot(spec: mujoco.MjSpec, bot: WELiBot, origin: np.ndarray = RAIL_CENTRE) -> None:
    """Rail, sliders, both limbs, the end effector, the loop-closing weld and the three motors."""
    p = bot.p
    wb = spec.worldbody
    m = p.masses
    lo, hi = p.rail_arc
    ts = np.linspace(lo, hi, 25)
    for k in range(len(ts) - 1):  # the arc rail, drawn as chords
        a, b = p.rail_radius * np.array([np.cos(ts[k]), np.sin(ts[k]), 0]), p.rail_radius * np.array(
            [np.cos(ts[k + 1]), np.sin(ts[k + 1]), 0])
        add_visual_geom(wb, f"welibot/rail{k}", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[*(origin + a), *(origin + b)],
                        size=[0.012, 0, 0], rgba=RAIL)
    arm = 0.01  # reflected rotor inertia of the gear motors [kg m^2] (assumption)
    # limb 1: slider 1 (hinge about Z through O), A_1 (active), B_1, C_1 (passive) and E
    def slider(k: int, reach: float, mass: float, rgba) -> mujoco.MjsBody:
        """Slider k on the rail (a hinge about Z through O) with its arm out to A_k at ``reach``."""
        s = _link(wb, f"welibot/slider{k}", origin, 0.0, 0.0, joint=f"welibot/slider{k}", axis=[0, 0, 1],
                  rng=(lo, hi), damping=0.2, armature=arm)
        set_inertial(s, mass, [0.5 * (p.rail_radius + reach), 0, 0], mass * np.array([1e-3, 5e-3, 5e-3]))
        add_visual_geom(s, f"welibot/slider{k}_arm", 0, 0, type=GEOM.mjGEOM_CAPSULE,
                        fromto=[p.rail_radius, 0, 0, reach, 0, 0], size=[0.012, 0, 0], rgba=METAL)
        add_visual_geom(s, f"welibot/slider{k}_block", 0, 0, type=GEOM.mjGEOM_BOX, pos=[p.rail_radius, 0, 0],
                        size=[0.02, 0.03, 0.025], rgba=rgba)
        return s

    s1 = slider(1, p.l11, m["SA1"], [0.2, 0.4, 0.8, 1])
    ab1 = _link(s1, "welibot/AB1", [p.l11, 0, 0], p.l21, m["AB1"], joint="welibot/A1", damping=0.2, armature=arm)
    bc1 = _link(ab1, "welibot/BC1", [p.l21, 0, 0], p.l31, m["BC1"], joint="welibot/B1")
    ee = _link(bc1, "welibot/E", [p.l31, 0, 0], 0.0, 0.0, joint="welibot/C1")
    set_inertial(ee, m["E"], [0, p.le, 0], m["E"] * np.full(3, 2e-3))  # CoM at P (eq. 43)
    c2_local = np.array([p.le * np.sin(p.alpha), p.le * (1 + np.cos(p.alpha)), 0.0])
    add_visual_geom(ee, "welibot/E_bracket1", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, p.le, 0],
                    size=[0.006, 0, 0], rgba=METAL)
    add_visual_geom(ee, "welibot/E_bracket2", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[0, p.le, 0, *c2_local],
                    size=[0.006, 0, 0], rgba=METAL)
    add_visual_geom(ee, "welibot/cuff", 0, 0, type=GEOM.mjGEOM_CYLINDER, pos=[0, p.le, 0.0], size=[0.035, 0.03, 0],
                    rgba=CUFF)
    ee.add_site(name="welibot/P", pos=[0, p.le, 0], size=[0.01, 0, 0], rgba=[1, 0, 0, 1])
    # limb 2: slider 2, the vertical hinge at A_2, hinges A_2, B_2, C_2 about d x Z, and the tip welded to E
    s2 = slider(2, p.l12, m["SA2"], [0.8, 0.3, 0.2, 1])
    a2 = _link(s2, "welibot/A2yaw", [p.l12, 0, 0], 0.0, 0.0, joint="welibot/A2z", axis=[0, 0, 1])
    ab2 = _link(a2, "welibot/AB2", [0, 0, 0], p.l22, m["AB2"], joint="welibot/A2")
    bc2 = _link(ab2, "welibot/BC2", [p.l22, 0, 0], p.l32, m["BC2"], joint="welibot/B2")
    _link(bc2, "welibot/tip2", [p.l32, 0, 0], 0.0, 0.0, joint="welibot/C2")
    weld = spec.add_equality(name="welibot/loop", type=mujoco.mjtEq.mjEQ_WELD, name1="welibot/E",
                             name2="welibot/tip2", objtype=mujoco.mjtObj.mjOBJ_BODY)
    # weld data: anchor on body2 (its origin, C_2), then body2's pose in body1's (E's) frame, torque scale
    weld.data = [0, 0, 0, *c2_local, *quat_axis_angle([0, 0, 1], -p.alpha), 1.0] + [0.0] * (len(weld.data) - 11)
    weld.solref = [0.002, 1.0]
    weld.solimp = [0.9999, 0.9999, 0.001, 0.5, 2.0]
    for name, lim in zip(ACTIVE, p.torque_limits):
        a = spec.add_actuator(name=name + "_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrlrange = [-lim, lim]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def add_arm(spec: mujoco.MjSpec, human: Human, place: ArmPlacement, origin: np.ndarray = RAIL_CENTRE,
            cuff: bool = True) -> None:
    """The human's arm from a fixed shoulder, torque-driven (motors limited by MVC x strength), optionally
    connected to the cuff at P."""
    s = SIDE_SUFFIX[place.side]
    ua, fa, hand = (human.segments[n + s] for n in ("upper_arm", "forearm", "hand"))
    wb = spec.worldbody
    torso = wb.add_body(name="human/torso", pos=list(origin), quat=list(HUMAN_TO_RAIL))
    add_visual_geom(torso, "human/torso_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE,
                    fromto=[0, 0, -0.25, 0, 0, place.shoulder_height + 0.05],
                    size=[0.13, 0, 0], rgba=CLOTH)
    sh = place.shoulder(human)
    sh_h = np.array([sh[1], -sh[0], sh[2]])  # rail frame -> human frame (inverse of HUMAN_TO_RAIL)
    upper = torso.add_body(name="human/upper_arm" + s, pos=list(sh_h))
    set_inertial(upper, ua.mass, ua.com, ua.inertia)
    passive = human.passive
    for jn in ARM_JOINTS[:3]:
        j = human.joints[jn + s]
        upper.add_joint(name="human/" + j.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(j.axis),
                        range=list(j.range), limited=mujoco.mjtLimited.mjLIMITED_TRUE, damping=passive.damping,
                        armature=passive.armature)
    r_ua = 0.045
    add_visual_geom(upper, "human/upper_arm_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, -ua.length],
                    size=[r_ua, 0, 0], rgba=CLOTH)
    fore = upper.add_body(name="human/forearm" + s, pos=[0, 0, -ua.length])
    # the hand is rigid with the forearm (no wrist joint: the cuff holds the forearm)
    m_fh = fa.mass + hand.mass
    hand_com = np.array([0, 0, -fa.length]) + hand.com
    com = (fa.mass * fa.com + hand.mass * hand_com) / m_fh
    I = np.diag(fa.inertia) + fa.mass * _parallel(fa.com - com) + np.diag(hand.inertia) + hand.mass * _parallel(
        hand_com - com)
    set_inertial(fore, m_fh, com, I)
    j = human.joints["elbow_flex" + s]
    fore.add_joint(name="human/" + j.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(j.axis), range=list(j.range),
                   limited=mujoco.mjtLimited.mjLIMITED_TRUE, damping=passive.damping, armature=passive.armature)
    add_visual_geom(fore, "human/forearm_geom", 0, 0, type=GEOM.mjGEOM_CAPSULE,
                    fromto=[0, 0, 0, 0, 0, -fa.length], size=[0.035, 0, 0], rgba=SKIN)
    add_visual_geom(fore, "human/hand_geom", 0, 0, type=GEOM.mjGEOM_ELLIPSOID, pos=list(hand_com),
                    size=[0.025, 0.045, 0.06], rgba=SKIN)
    cuff_pt = [0.0, 0.0, -place.cuff_fraction * fa.length]
    fore.add_site(name="human/cuff", pos=cuff_pt, size=[0.012, 0, 0], rgba=[0, 0.6, 1, 1])
    upper.add_site(name="human/shoulder", pos=[0, 0, 0], size=[0.015, 0, 0])
    for jn in ARM_JOINTS:
        j = human.joints[jn + s]
        a = spec.add_actuator(name="human/" + j.name + "_motor", target="human/" + j.name,
                              trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrlrange = [-float(j.torque_limits[0]), float(j.torque_limits[1])]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    if cuff:
        c = spec.add_equality(name="welibot/cuff", type=mujoco.mjtEq.mjEQ_CONNECT, name1="human/forearm" + s,
                              name2="welibot/E", objtype=mujoco.mjtObj.mjOBJ_BODY)
        c.solref = [0.004, 1.0]
        c.solimp = [0.9999, 0.9999, 0.001, 0.5, 2.0]
        c.data = [*cuff_pt, 0.0, 0.0, 0.0] + [0.0] * (len(c.data) - 6)  # body2 point set by build_welibot_scene


def _parallel(r: np.ndarray) -> np.ndarray:
    r = np.asarray(r, float)
    return (r @ r) * np.eye(3) - np.outer(r, r)


def build_welibot_scene(bot: WELiBot, human: Human | None, place: ArmPlacement = ArmPlacement(),
                        timestep: float = 0.002) -> mujoco.MjModel:
    """Compiled model: WELiBot alone (``human=None``) or with the human arm in the cuff."""
    spec = _new_spec("srl_gym_welibot", timestep)
    add_welibot(spec, bot)
    if human is not None:
        add_arm(spec, human, place)
    _cameras(spec)
    model = spec.compile()
    if human is not None:
        # the compiler fills a connect's body2 point from qpos0 (not an assembled configuration): set it to the
        # cuff centre P in E's frame (eq_data = [anchor on body1, anchor on body2, ...])
        model.eq_data[model.equality("welibot/cuff").id, 3:6] = [0.0, bot.p.le, 0.0]
    return model


def build_arm_model(human: Human, place: ArmPlacement = ArmPlacement(), timestep: float = 0.002) -> mujoco.MjModel:
    """The same arm without the robot: unassisted inverse dynamics and the human's reference IK."""
    spec = _new_spec("srl_gym_welibot_arm", timestep)
    add_arm(spec, human, place, cuff=False)
    return spec.compile()


def _new_spec(name: str, timestep: float) -> mujoco.MjSpec:
    spec = new_spec(name, timestep)
    spec.option.jacobian = mujoco.mjtJacobian.mjJAC_DENSE  # small model; close_loop reads efc_J densely
    add_room(spec, (2.0, 2.0))
    return spec


def _cameras(spec: mujoco.MjSpec) -> None:
    wb = spec.worldbody
    c = RAIL_CENTRE
    wb.add_camera(name="side", pos=[c[0] + 1.4, c[1] + 0.25, c[2] + 0.35], xyaxes=[0, 1, 0, -0.25, 0, 1], fovy=45)
    wb.add_camera(name="front", pos=[c[0] + 0.25, c[1] + 1.5, c[2] + 0.45], xyaxes=[-1, 0, 0, 0, -0.3, 1], fovy=45)
    wb.add_camera(name="top", pos=[c[0] + 0.1, c[1] + 0.2, c[2] + 1.6], xyaxes=[1, 0, 0, 0, 1, 0], fovy=50)


PASSIVE = ("welibot/B1", "welibot/C1", "welibot/A2z", "welibot/A2", "welibot/B2", "welibot/C2")


def set_assembled(model: mujoco.MjModel, data: mujoco.MjData, bot: WELiBot, theta) -> None:
    """Write the active joints ``theta`` and the analytic passive angles of that configuration into ``data``."""
    J = bot.joint_positions(theta)
    values = (*np.asarray(theta, float), J["theta31"], J["theta41"], J["psi2"], J["theta22"], J["theta32"],
              J["theta42"])
    for name, v in zip((*ACTIVE, *PASSIVE), values):
        data.qpos[model.joint(name).qposadr[0]] = v


def close_loop(model: mujoco.MjModel, data: mujoco.MjData, theta, iters: int = 50, tol: float = 1e-13) -> float:
    """Assemble the 4R-5R loop with MuJoCo's own constraint kinematics: the active joints set to ``theta``,
    Gauss-Newton on the passive joints (from their current values) until the loop weld's residual vanishes.
    Returns the final residual norm (independent of the analytic solution, so tests can compare the two)."""
    eq = model.equality("welibot/loop").id
    qa = [model.joint(n).qposadr[0] for n in ACTIVE]
    qp = np.array([model.joint(n).qposadr[0] for n in PASSIVE])
    vp = np.array([model.joint(n).dofadr[0] for n in PASSIVE])
    data.qpos[qa] = theta
    res = np.inf
    for _ in range(iters):
        mujoco.mj_forward(model, data)
        rows = np.flatnonzero((data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (data.efc_id == eq))
        r = data.efc_pos[rows]
        res = float(np.linalg.norm(r))
        if res < tol:
            break
        J = data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv)[np.ix_(rows, vp)]
        data.qpos[qp] -= np.linalg.lstsq(J, r, rcond=None)[0]
    return res
