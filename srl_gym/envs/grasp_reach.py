"""``srl_gym/GraspReach-v0``: the waist-mounted SRL grasps an object the standing human cannot reach."""

from __future__ import annotations

import mujoco
import numpy as np

from srl_gym.design import DESIGN_LB, DESIGN_UB, SRLDesign
from srl_gym.envs.actuation import SRLActuation
from srl_gym.envs.base import EMGPair, SRLEnv, check_number, sum_terms
from srl_gym.envs.physics import JointGroup, Physics, StanceLegs, inverse_dynamics
from srl_gym.fastmath import clip, norm
from srl_gym.human import LEG_JOINTS, SIDE_SUFFIX, SIDES, Human, HumanConfig, make_human
from srl_gym.kinematics import joint_positions, point_jacobian, srl_chain
from srl_gym.models import make_scene
from srl_gym.models.scene import (
    GRASP_OBJECTS,
    SHELF_TOP_FRACTION,
    TABLE_TOP_FRACTION,
    grasp_object_park,
    make_human_scene,
)

#: Placement regions (x, y ranges in the world [m]; the human stands at the origin facing +x, the SRL
#: is on the right, -y). The table's far half and the low shelf (0.53 m high, to the front right) are
#: beyond the reach of the standing human's hand.
REGIONS = {
    "table": ((0.35, 0.72), (-0.60, -0.15)),
    "shelf": ((0.38, 0.62), (-0.95, -0.79)),
    # the table's far part, clear of the human's hand as it rises to take an object (HandoverEnv's default)
    "table_far": ((0.52, 0.72), (-0.60, -0.15)),
}

#: SRL joint angles at the start of an episode [rad]: q1 lifts the straight limb to horizontal, q2 turns
#: it forward: the limb points straight ahead at waist height, above the table and its objects.
READY_POSTURE = np.array([np.pi / 2, np.pi / 2, 0.0, 0.0])
SRL_JOINTS = ("srl/q1", "srl/q2", "srl/q3", "srl/q4")


def object_half_height(name: str) -> float:
    """Height of an upright object's centre above the surface it stands on [m]."""
    kind, size, _, _ = GRASP_OBJECTS[name]
    if kind in ("cylinder", "box"):
        return float(size[-1])
    if kind == "sphere":
        return float(size[0])
    return float(size[0] + size[1])  # capsule: radius + half-length


class SRLTip:
    """The gripper tip of the upper-limb SRL for ``ee_delta``: position in the pelvis frame and its analytic point
    Jacobian (`srl_gym.kinematics.point_jacobian`, Huo eqs. 5-7) at the current joint angles."""

    dims = 3

    def __init__(self, physics: StandingPhysics):
        self.physics = physics
        self.chain = srl_chain(physics.scene.design, physics.scene.structure, physics.scene.human, "upper")

    def position(self) -> np.ndarray:
        return joint_positions(self.chain, self.physics.srl.q[None])[0, 0, -1]

    def jacobian(self) -> np.ndarray:
        return point_jacobian(self.chain, self.physics.srl.q[None])[0, 0]


class StandingPhysics(Physics):
    """The standing scene (``grasp_reach`` / ``handover``): the human with its pelvis welded to the world, the
    upper-limb SRL on the pelvis, the table, the shelf and the objects.

    The EMG joints are all the human's joints. Their torques with the SRL (:meth:`human_effort_torque`) are the
    human's motor torques, except the legs, which carry the weld's wrench as stance legs (`StanceLegs`): the SRL's
    weight and reactions reach the hips, knees and ankles. :meth:`unassisted_torque` is the same for the human-only
    scene along the same motion (inverse dynamics).
    """

    def __init__(self, scene, human: Human):
        super().__init__(scene.model)
        m, d = self.model, self.data
        self.scene = scene
        names = [m.joint(i).name for i in range(m.njnt)]
        self.human = JointGroup(m, d, [n for n in names if n.startswith("human/") and n != "human/root"])
        self.srl = JointGroup(m, d, SRL_JOINTS)
        self.human_joint_names = tuple(n.removeprefix("human/") for n in self.human.names)
        self.objects = list(GRASP_OBJECTS)
        self.obj_body = {n: m.body(f"object/{n}").id for n in self.objects}
        self.obj_geom = {n: m.geom(f"object/{n}_geom").id for n in self.objects}
        self.obj_qadr = {n: m.joint(f"object/{n}_free").qposadr[0] for n in self.objects}
        self.obj_vadr = {n: m.joint(f"object/{n}_free").dofadr[0] for n in self.objects}
        self.grip_act = m.actuator("srl/gripper_pressure").id
        self.grip_geom = m.geom("srl/gripper").id
        self.ee_site = m.site("srl/site_ee").id
        self.pivot = m.body("srl/base").id
        self.legs = [tuple(f"human/{j}{SIDE_SUFFIX[s]}" for j in LEG_JOINTS) for s in SIDES]
        self._leg_cols = [np.array([self.human.names.index(j) for j in leg]) for leg in self.legs]
        strength = [np.maximum(-self.human.torque_limits[c, 0], self.human.torque_limits[c, 1])
                    for c in self._leg_cols]
        feet = [f"human/foot{SIDE_SUFFIX[s]}" for s in SIDES]
        self.stance = StanceLegs(m, "human/pelvis", self.legs, feet, strength)
        # the same human alone (no SRL) for the unassisted reference
        self.ref_model = make_human_scene(human, scene.task)
        self.ref_data = mujoco.MjData(self.ref_model)
        self.ref_human = JointGroup(self.ref_model, self.ref_data, self.human.names)
        self.ref_stance = StanceLegs(self.ref_model, "human/pelvis", self.legs, feet, strength)
        self._Mqacc = np.zeros(m.nv)
        self._acc = np.zeros(m.nv)

    # ------------------------------------------------------------------------------ geometry
    def ee_position(self) -> np.ndarray:
        """Gripper tip [m] (world)."""
        return self.data.site_xpos[self.ee_site].copy()

    def pivot_position(self) -> np.ndarray:
        """The SRL's q1 pivot [m] (world)."""
        return self.data.xpos[self.pivot].copy()

    def object_position(self, name: str) -> np.ndarray:
        return self.data.xpos[self.obj_body[name]].copy()

    def object_velocity(self, name: str) -> np.ndarray:
        va = self.obj_vadr[name]
        return self.data.qvel[va : va + 3].copy()

    def in_contact(self, g1: int, g2: int) -> bool:
        d = self.data
        if d.ncon == 0:
            return False
        pairs = d.contact.geom[: d.ncon]
        return bool(np.any(((pairs[:, 0] == g1) & (pairs[:, 1] == g2)) | ((pairs[:, 0] == g2) & (pairs[:, 1] == g1))))

    def gripper_touches(self, name: str) -> bool:
        """A contact (within the gripper's 1 cm reach) pairs the gripper with object ``name``."""
        return self.in_contact(self.grip_geom, self.obj_geom[name])

    def obstacle_boxes(self, margin: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Axis-aligned boxes (lo, hi) of the table and the shelf grown by ``margin`` [m]."""
        boxes = []
        for name in ("table", "shelf"):
            try:
                g = self.model.geom(name)
            except KeyError:
                continue
            c, h = self.data.geom_xpos[g.id], self.model.geom_size[g.id]
            boxes.append((c - h - margin, c + h + margin))
        return boxes

    # ------------------------------------------------------------------------------ the human
    def posture_torque(self, ref: np.ndarray, kp: float, kd: float) -> np.ndarray:
        """Posture-holding human: computed-torque PD to ``ref``, tau = M_hh (kp e - kd de) + bias, with the human
        block of the joint-space inertia M (the joints are coupled; a per-joint gain holding for frame_skip steps made
        the light wrist and shoulder chain oscillate), clipped to the strength limits (MVC x strength factor per
        direction)."""
        d, h = self.data, self.human
        v = h.vadr
        self._acc[v] = kp * (ref - d.qpos[h.qadr]) - kd * d.qvel[v]
        mujoco.mj_mulM(self.model, d, self._Mqacc, self._acc)  # M_hh acc: the other dofs' accelerations are zero
        tau = self._Mqacc[v] + d.qfrc_bias[v]
        return clip(tau, h.torque_limits[:, 0], h.torque_limits[:, 1])

    def human_effort_torque(self) -> np.ndarray:
        """The human's joint torques with the SRL [N m] (EMG joints order): motor torques, the legs as stance legs
        (`StanceLegs`: their free-hanging dynamics M qdd + bias - passive plus the ground's load)."""
        m, d = self.model, self.data
        tau = self.human.torque.copy()
        mujoco.mj_mulM(m, d, self._Mqacc, d.qacc)
        hang = self._Mqacc + d.qfrc_bias - d.qfrc_passive
        legs = self.stance.torques(m, d, self.stance.hanging_torques(m, d, hang))
        for c, t in zip(self._leg_cols, legs):
            tau[c] = t
        return clip(tau, self.human.torque_limits[:, 0], self.human.torque_limits[:, 1])

    def unassisted_state(self) -> np.ndarray:
        """The human's joint positions, velocities and accelerations (3 n,): what the unassisted reference needs."""
        d, h = self.data, self.human
        return np.concatenate([d.qpos[h.qadr], d.qvel[h.vadr], d.qacc[h.vadr]])

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """Inverse dynamics of the human-only scene along the human's actual motion (or a recorded
        ``unassisted_state``), the legs as stance legs."""
        h, r = self.human, self.ref_human
        rm, rd = self.ref_model, self.ref_data
        s = self.unassisted_state() if state is None else np.asarray(state, float)
        n = len(h)
        qfrc = inverse_dynamics(rm, rd, r.qadr, r.vadr, s[:n], s[n:2 * n], s[2 * n:])
        tau = qfrc[r.vadr]
        legs = self.ref_stance.torques(rm, rd, self.ref_stance.hanging_torques(rm, rd, qfrc + rd.qfrc_constraint))
        for c, t in zip(self._leg_cols, legs):
            tau[c] = t
        return clip(tau, h.torque_limits[:, 0], h.torque_limits[:, 1])


class GraspReachEnv(SRLEnv):
    """The SRL of Huo et al. (2025) in upper-limb mode grasps and lifts an object (Huo §IV-B/C-2).

    A standing human (pelvis fixed, as the paper's subjects keep their lower body still; optional trunk sway) wears
    the SRL on the right. Each episode puts one object - a wide cup, an orange, a box or a bottle - at a random
    place on the table or the shelf, mostly beyond the human's own reach. The pneumatic soft gripper is an adhesion
    actuator on the gripper body: it only holds what it touches. The human's legs carry what the pelvis weld holds
    (`StandingPhysics`), so the EMG proxy sees the cost of wearing and using the SRL.

    ## Action space
    ``Box(-1, 1, (5,))`` (``ee_delta``: 4): the SRL's four joints in the ``action_mode`` (`srl_gym.envs.actuation`):
    ``"torque"`` (default) torques of q1..q4 as fractions of each motor's peak torque (108 / 108 / 24.8 / 24.8 N m);
    ``"joint_pd"`` set points inside the joint ranges; ``"ee_delta"`` three actions moving the gripper tip's goal
    (pelvis frame x, y, z, up to ``ee_step`` m per step). The last action is the gripper pressure (-1 = vented,
    1 = full; 30 N adhesion at full pressure).

    ## Observation space
    ``Box(-inf, inf, (24,))`` (29 with ``design_in_obs``), float64:

    | index | observation | unit |
    |---|---|---|
    | 0-3 | SRL joint angles q1..q4 | rad |
    | 4-7 | SRL joint velocities | rad/s |
    | 8-10 | gripper tip position relative to the SRL pivot (world axes) | m |
    | 11-13 | object position relative to the gripper tip | m |
    | 14-16 | object linear velocity | m/s |
    | 17 | object lift above its starting height | m |
    | 18 | gripper pressure command (0..1) | - |
    | 19 | 1 if the gripper touches the object | - |
    | 20-23 | one-hot object type (cup, orange, box, bottle) | - |
    | 24-28 | design (l1..l4, c) normalised to [0, 1] (only with ``design_in_obs``) | - |

    ## Rewards
    ``reward_reach`` = w_reach (1 - tanh(d / reach_scale)) with d the tip-object distance; ``reward_grasp`` = w_grasp x
    pressure while touching; ``reward_lift`` = w_lift x min(lift / lift_height, 1) while touching;
    ``reward_ctrl`` = -w_ctrl ||tau / tau_peak||^2 (the motors' torques, in every action mode). The reward is their sum;
    every term is in ``info``.

    ## Starting state
    The keyframe posture (standing, arms hanging), the SRL at ``READY_POSTURE`` + U(-0.02, 0.02) rad, the target object
    upright at a uniform place of the placement region with a uniform yaw, the other objects parked.

    ## Episode end
    Truncation at the registered limit (300 steps = 6 s with ``frame_skip=10``). Termination when the object falls
    (0.2 m below its start) or the physics diverges. ``info["is_success"]`` latches once the object has been held
    ``lift_height`` above its start for ``hold_time`` seconds.

    ## Info
    The ``reward_*`` terms, ``emg`` (every muscle group, with the SRL), ``tau_unassisted`` (the unassisted torques of
    the human's joints, `StandingPhysics.unassisted_torque`, with ``unassisted_emg="torque"`` or ``"step"``; by default
    the record ``unassisted_state`` they are computed from in ``episode_metrics``, together with their activations;
    ``"step"`` adds every ``info["emg_unassisted"]``), ``is_success``, ``object``, ``placement``,
    ``distance``, ``held_s``.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``objects`` | all four | object types drawn per episode |
    | ``placement`` | ``"table"`` | ``"table"``, ``"shelf"``, ``"table_far"`` or ``"any"`` (table or shelf) |
    | ``lift_height`` | 0.05 | lift for success [m] |
    | ``hold_time`` | 0.5 | hold for success [s] |
    | ``reach_weight``, ``grasp_weight``, ``lift_weight``, ``ctrl_cost_weight`` | 1, 1, 5, 0.05 | reward weights |
    | ``reach_scale`` | 0.1 | distance scale of the reach term [m] |
    | ``torso_sway_deg`` | 0 | amplitude of a 0.25 Hz trunk sway of the human [deg] |
    | ``design`` | ``None`` (Huo's optimum) | preset name, 5-vector or `SRLDesign` |
    | ``human`` | ``None`` (healthy male) | human config name, `HumanConfig` or `Human` |
    | ``randomize_design`` | False | a uniform random design in Huo eq. (3)'s bounds at every reset |
    | ``design_in_obs`` | False | append the normalised design to the observation |
    | ``frame_skip`` | 10 | physics steps (2 ms) per env step |
    | ``action_mode`` | ``"torque"`` | ``"torque"``, ``"joint_pd"``, ``"ee_delta"`` |
    | ``pd_bandwidth_hz``, ``pd_damping_ratio`` | 4, 1 | PD loop of the position modes |
    | ``ee_step`` | 0.02 | largest goal move per step and axis in ``ee_delta`` [m] |
    | ``human_bandwidth_hz``, ``human_damping_ratio`` | 2, 1 | the human's posture controller |
    | ``unassisted_emg`` | ``"episode"`` | ``"episode"``, ``"torque"`` or ``"step"`` (see Info) |
    | ``emg_model`` | ``"torque_share"`` | ``"torque_share"`` only (MyoLeg / MyoArm have no trunk or neck) |
    | ``render_mode``, ``width``, ``height``, ``camera_name`` | None, 480, 480, ``"track"`` | rendering |

    ## Version history
    - v0: initial version; the env-layer release (one base, physics accessors, action modes, stance legs in the EMG
      proxy, reward scale kwargs) kept v0's trajectories in torque mode.
      The speed release (issue 17) computes the unassisted reference only when asked: by default ``info`` carries
      ``unassisted_state`` and ``episode_metrics`` computes the torques and activations from it (same values);
      ``unassisted_emg="torque"`` keeps the per-step ``tau_unassisted`` of before.
    """

    task = "grasp_reach"
    env_id = "srl_gym/GraspReach-v0"
    #: the plot's muscles (`srl_gym.media`): trunk and hip abductors, which carry the asymmetric SRL's weight and
    #: reactions (Huo §VI names compensations of the torso as the open cost of wearing the SRL; it measured no EMG
    #: while grasping), and the anterior deltoids
    PLOT_MUSCLES = ("erector_spinae_r", "erector_spinae_l", "obliques_r", "obliques_l", "gluteus_medius_r",
                    "gluteus_medius_l", "anterior_deltoid_r", "anterior_deltoid_l")
    RESET_OPTIONS = ()

    def __init__(
        self,
        objects: tuple[str, ...] = ("cup", "orange", "box", "bottle"),
        placement: str = "table",
        lift_height: float = 0.05,
        hold_time: float = 0.5,
        reach_weight: float = 1.0,
        grasp_weight: float = 1.0,
        lift_weight: float = 5.0,
        ctrl_cost_weight: float = 0.05,
        reach_scale: float = 0.1,
        torso_sway_deg: float = 0.0,
        design: SRLDesign | str | np.ndarray | list | None = None,
        human: Human | HumanConfig | str | None = None,
        frame_skip: int = 10,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str = "track",
        randomize_design: bool = False,
        design_in_obs: bool = False,
        human_bandwidth_hz: float = 2.0,
        human_damping_ratio: float = 1.0,
        action_mode: str = "torque",
        pd_bandwidth_hz: float = 4.0,
        pd_damping_ratio: float = 1.0,
        ee_step: float = 0.02,
        unassisted_emg: str = "episode", emg_model: str = "torque_share",
    ):
        eid = self.env_id
        objects = tuple(objects) if not isinstance(objects, str) else (objects,)
        unknown = [o for o in objects if o not in GRASP_OBJECTS]
        if unknown or not objects:
            raise ValueError(f"{eid}: objects must be a non-empty subset of {list(GRASP_OBJECTS)}, got {objects!r}")
        if placement not in (*REGIONS, "any"):
            raise ValueError(f"{eid}: placement must be one of {[*REGIONS, 'any']}, got {placement!r}")
        self.lift_height = check_number(eid, "lift_height", lift_height, 0.0, 1.0, low_open=True)
        self.hold_time = check_number(eid, "hold_time", hold_time, 0.0, 10.0)
        self.w = {k: check_number(eid, f"{k}_weight" if k != "ctrl" else "ctrl_cost_weight", v, 0.0, 1e6)
                  for k, v in (("reach", reach_weight), ("grasp", grasp_weight), ("lift", lift_weight),
                               ("ctrl", ctrl_cost_weight))}
        self.reach_scale = check_number(eid, "reach_scale", reach_scale, 0.0, 10.0, low_open=True)
        self.torso_sway = np.deg2rad(check_number(eid, "torso_sway_deg", torso_sway_deg, 0.0, 30.0))
        self.human_bandwidth = 2.0 * np.pi * check_number(eid, "human_bandwidth_hz", human_bandwidth_hz, 0.0, 50.0,
                                                          low_open=True)
        self.human_zeta = check_number(eid, "human_damping_ratio", human_damping_ratio, 0.0, 10.0, low_open=True)
        self._pd = (check_number(eid, "pd_bandwidth_hz", pd_bandwidth_hz, 0.0, 50.0, low_open=True),
                    check_number(eid, "pd_damping_ratio", pd_damping_ratio, 0.0, 10.0, low_open=True),
                    check_number(eid, "ee_step", ee_step, 0.0, 0.5, low_open=True))
        self._check_common(render_mode=render_mode, frame_skip=frame_skip, width=width, height=height,
                           camera_name=camera_name, action_mode=action_mode, unassisted_emg=unassisted_emg,
                           emg_model=emg_model)
        self.objects, self.placement = objects, placement
        self.randomize_design = bool(randomize_design)
        self.design_in_obs = bool(design_in_obs)
        self.human: Human = make_human(human)
        self._base_design = SRLDesign.coerce(design)
        self._build(self._base_design)
        self.emg = EMGPair(self.human, self.physics.human_joint_names)
        n_srl = 3 if action_mode == "ee_delta" else 4
        self._setup(self._obs_size(), n_srl + 1)

    def _obs_size(self) -> int:
        return 20 + len(GRASP_OBJECTS) + (5 if self.design_in_obs else 0)

    # ------------------------------------------------------------------------------ model
    def _build(self, design: SRLDesign) -> None:
        """(Re)build the scene for ``design`` (a new model: the renderer is dropped)."""
        scene = make_scene(design, self.human, self.task)
        self.physics = StandingPhysics(scene, self.human)
        self.design = design
        self.structure = scene.structure
        bw, zeta, step = self._pd
        self.actuation = SRLActuation(self.model, self.data, self.physics.srl, self.action_mode,
                                      end_effector=SRLTip(self.physics) if self.action_mode == "ee_delta" else None,
                                      bandwidth_hz=bw, damping_ratio=zeta, ee_step=step)
        self._calibrated = False
        self._human_ref = self.model.key_qpos[0][self.physics.human.qadr].copy()
        self._human_ref0 = self._human_ref.copy()
        self._lumbar_i = self.physics.human.names.index("human/lumbar_flex")
        self._drop_renderer()

    def set_design(self, design: SRLDesign | str | np.ndarray | list) -> None:
        """Rebuild the model for ``design`` (takes effect at the next ``reset``; the spaces do not change)."""
        self._base_design = SRLDesign.coerce(design)
        self._build(self._base_design)

    def design_features(self) -> np.ndarray:
        """(l1..l4, c) of the current design normalised to [0, 1] by Huo eq. (3)'s bounds."""
        return ((self.design.to_vector() - DESIGN_LB) / (DESIGN_UB - DESIGN_LB)).astype(np.float64)

    # ------------------------------------------------------------------------------ episode
    def _reset_task(self, options: dict) -> dict:
        if self.randomize_design:
            self._build(SRLDesign.from_vector(self.np_random.uniform(DESIGN_LB, DESIGN_UB)))
        p = self.physics
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        self._human_ref = self._human_ref0.copy()
        rng = self.np_random
        self.target = self.objects[int(rng.integers(len(self.objects)))]
        for i, n in enumerate(p.objects):
            a = p.obj_qadr[n]
            self.data.qpos[a : a + 3] = grasp_object_park(i)
            self.data.qpos[a + 3 : a + 7] = [1, 0, 0, 0]
        region = self.placement if self.placement != "any" else ("table", "shelf")[int(rng.integers(2))]
        (x0, x1), (y0, y1) = REGIONS[region]
        top = (TABLE_TOP_FRACTION if region.startswith("table") else SHELF_TOP_FRACTION) * self.human.height
        half_h = object_half_height(self.target)
        pos = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), top + half_h + 0.002])
        a = p.obj_qadr[self.target]
        self.data.qpos[a : a + 3] = pos
        yaw = rng.uniform(-np.pi, np.pi)
        self.data.qpos[a + 3 : a + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        # ready posture (limb straight ahead at waist height, above the table and its objects) plus small
        # joint noise, as Gymnasium's MuJoCo envs do
        self.data.qpos[p.srl.qadr] = READY_POSTURE + rng.uniform(-0.02, 0.02, len(p.srl))
        self.start_height = pos[2]
        self.region = region
        self._pressure = 0.0
        self._held = 0.0
        self._success = False
        self._t = 0.0
        self._kp = self.human_bandwidth**2
        self._kd = 2.0 * self.human_zeta * self.human_bandwidth
        self._reset_extra()
        mujoco.mj_forward(self.model, self.data)
        if not self._calibrated:  # PD gains of the position modes at the ready posture of this model
            self.actuation.calibrate()
            self._calibrated = True
        self.actuation.reset()
        return {"design": self.design.to_vector(), **self._get_info()}

    def _reset_extra(self) -> None:
        """Hook of the handover task."""

    # ------------------------------------------------------------------------------ step parts
    def human_control(self, ref: np.ndarray | None = None) -> np.ndarray:
        """The built-in human's torques at the current state (posture controller to ``ref``, default the current
        reference posture ``human_reference``), within its strength."""
        return self.physics.posture_torque(self._human_ref if ref is None else ref, self._kp, self._kd)

    @property
    def human_reference(self) -> np.ndarray:
        """The posture the built-in human holds now [rad] (``physics.human`` joint order)."""
        return self._human_ref.copy()

    def _control(self, a: np.ndarray, human_torque: np.ndarray | None = None) -> None:
        """``human_torque`` (one torque per joint of ``physics.human`` [N m], within the strength limits) replaces
        the built-in posture controller for this step: the human agent of `srl_gym.multiagent` drives the same env
        this way."""
        p = self.physics
        self.data.ctrl[p.human.act] = self.human_control() if human_torque is None else human_torque
        self.actuation.apply(a[: self.actuation.n])
        self._pressure = float(0.5 * (clip(a[-1], -1.0, 1.0) + 1.0))
        self.data.ctrl[p.grip_act] = self._pressure
        self._t += self.dt
        if self.torso_sway:
            self._human_ref[self._lumbar_i] = self._human_ref0[self._lumbar_i] + self.torso_sway * np.sin(
                2 * np.pi * self._t / 4.0)

    def touching(self) -> bool:
        """The gripper touches the target object."""
        return self.physics.gripper_touches(self.target)

    def tip_to_object(self) -> np.ndarray:
        """Object centre minus gripper tip [m] (world axes)."""
        p = self.physics
        return self.data.xpos[p.obj_body[self.target]] - self.data.site_xpos[p.ee_site]

    def object_position(self) -> np.ndarray:
        """The target object's centre [m] (world)."""
        return self.physics.object_position(self.target)

    def _get_obs(self) -> np.ndarray:
        d, p = self.data, self.physics
        obj = p.obj_body[self.target]
        va = p.obj_vadr[self.target]
        onehot = np.zeros(len(p.objects))
        onehot[p.objects.index(self.target)] = 1.0
        parts = [
            d.qpos[p.srl.qadr], d.qvel[p.srl.vadr],
            d.site_xpos[p.ee_site] - d.xpos[p.pivot], self.tip_to_object(), d.qvel[va : va + 3],
            [d.xpos[obj][2] - self.start_height], [self._pressure], [float(self.touching())], onehot,
        ]
        if self.design_in_obs:
            parts.append(self.design_features())
        return np.concatenate(parts).astype(np.float64)

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        dist = norm(self.tip_to_object())
        touch = self.touching()
        lift = float(self.data.xpos[self.physics.obj_body[self.target]][2] - self.start_height)
        if touch and lift >= self.lift_height:
            self._held += self.dt
        else:
            self._held = 0.0
        if self._held >= self.hold_time:
            self._success = True
        terms = {
            "reward_reach": self.w["reach"] * (1.0 - float(np.tanh(dist / self.reach_scale))),
            "reward_grasp": self.w["grasp"] * self._pressure * float(touch),
            "reward_lift": self.w["lift"] * min(max(lift, 0.0) / self.lift_height, 1.0) * float(touch),
            "reward_ctrl": -self.w["ctrl"] * float(np.sum(np.square(self.actuation.torque_fraction()))),
        }
        return sum_terms(terms), terms

    def _terminated(self) -> bool:
        return bool(self.data.xpos[self.physics.obj_body[self.target]][2] < self.start_height - 0.2)

    def _effort_torque(self) -> np.ndarray:
        return self.physics.human_effort_torque()

    def unassisted_state(self) -> np.ndarray:
        return self.physics.unassisted_state()

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        return self.physics.unassisted_torque(state)

    def _get_info(self) -> dict:
        if not hasattr(self, "target"):
            return {}
        return {"is_success": bool(self._success), "object": self.target, "placement": self.region,
                "distance": norm(self.tip_to_object()), "held_s": float(self._held)}

    def episode_metrics(self, infos: list[dict]) -> dict:
        out = super().episode_metrics(infos)
        dist = [i["distance"] for i in infos if "distance" in i]
        if dist:
            out["distance_final"] = float(dist[-1])
            out["distance_mean"] = float(np.mean(dist))
        return out
