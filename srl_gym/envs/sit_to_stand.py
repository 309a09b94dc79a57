"""``srl_gym/SitToStand-v0``: the lower-limb SRL braces on the floor and supports a human rising from a chair."""

from __future__ import annotations

import mujoco
import numpy as np

from srl_gym.design import SRLDesign
from srl_gym.envs.actuation import SRLActuation
from srl_gym.envs.base import EMGPair, SRLEnv, check_number, sum_terms
from srl_gym.envs.human_kernels import MAX_SHARE, computed_torque_pd, split_sides_into
from srl_gym.envs.physics import JointGroup, Physics, inverse_dynamics
from srl_gym.fastmath import clip
from srl_gym.human import SIDE_SUFFIX, SIDES, Human, make_human
from srl_gym.human_motion import seated_on, sts_motion, sts_reference
from srl_gym.kinematics import joint_positions, point_jacobian, srl_chain, srl_lower_ik
from srl_gym.models.sts import THIGH_RADIUS, build_sts_scene, sts_pendulum
from srl_gym.robot import SRLStructure

HUMAN_JOINTS = ("human/ankle", "human/knee", "human/hip")
EMG_JOINTS = ("ankle_flex", "knee_flex", "hip_flex")  # the anatomical joints of the three hinges
SRL_JOINTS = ("srl/q2", "srl/q3")
MUSCLES = ("vastus_lateralis", "rectus_femoris", "gluteus_maximus")  # Huo §IV-D (vastus lateralis measured)
STAND_KNEE, STAND_HIP = np.deg2rad(15.0), np.deg2rad(20.0)
SEAT_AHEAD_OF_HIP = 0.12  # the seat's front edge ahead of the seated hip joint [m]: under the buttocks and thighs
GRF_FILTER_S = 0.05  # time constant of the low-pass filter before taking GRF peaks [s]
SEATED_GAIN = 0.1  # knee/ankle PD gains while seated, relative to the rise (legs at rest, not pushing the chair)


class LowerLimbFoot:
    """The lower-limb SRL's foot for ``ee_delta``: (x, z) in the sagittal plane of the pelvis frame and the analytic
    point Jacobian w.r.t. q2, q3 (`srl_gym.kinematics`, Huo eqs. 5-7; q1, q4 locked)."""

    dims = 2

    def __init__(self, design: SRLDesign, structure: SRLStructure, human: Human, joints: JointGroup):
        self.chain = srl_chain(design, structure, human, "lower")
        self.joints = joints

    def position(self) -> np.ndarray:
        return joint_positions(self.chain, self.joints.q[None])[0, 0, -1][[0, 2]]

    def jacobian(self) -> np.ndarray:
        return point_jacobian(self.chain, self.joints.q[None])[0, 0][[0, 2]]


class SitToStandPhysics(Physics):
    """The sagittal STS scene (`srl_gym.models.sts`): the lumped human (ankle, knee, hip hinges of both legs) on a
    chair, the lower-limb SRL (q2, q3; None without the SRL) and its floor pin, and the same scene without the SRL
    for the unassisted reference."""

    def __init__(self, model: mujoco.MjModel, ref_model: mujoco.MjModel, with_srl: bool):
        super().__init__(model)
        m, d = self.model, self.data
        self.human = JointGroup(m, d, HUMAN_JOINTS)
        self.srl = JointGroup(m, d, SRL_JOINTS) if with_srl else None
        self.brace = m.equality("srl/brace").id if with_srl else None
        self.foot_site = m.site("srl/foot").id if with_srl else None
        self.hip_site = m.site("human/hip").id
        self.shin = m.body("human/shin").id
        self.hat = m.body("human/hat").id
        self.ref_model = ref_model
        self.ref_data = mujoco.MjData(ref_model)
        self.ref_human = JointGroup(ref_model, self.ref_data, HUMAN_JOINTS)
        self.ref_hat = ref_model.body("human/hat").id
        self._jac = np.zeros((3, m.nv))
        self._M = np.zeros((m.nv, m.nv))
        self.human_q0, self.human_v0 = self.human.first_addresses()  # the compiled human reads them as one run

    def hip_position(self) -> np.ndarray:
        """The human's hip joint (x, z) [m]."""
        return self.data.site_xpos[self.hip_site][[0, 2]].copy()

    def com_x(self) -> float:
        """Whole-body CoM x [m] (the feet are at x = 0)."""
        return float(self.data.subtree_com[self.shin][0])

    def pelvis_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and rotation matrix of the HAT (pelvis) body, world."""
        return self.data.xpos[self.hat].copy(), self.data.xmat[self.hat].reshape(3, 3).copy()

    def pelvis_pose_at(self, posture: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and rotation matrix of the HAT (pelvis) body at the lumped ``posture`` (ankle, knee, hip
        [rad]): kinematics of the human-only model (its scratch data, shared with the unassisted reference)."""
        r = self.ref_human
        self.ref_data.qpos[r.qadr] = np.asarray(posture, dtype=float)
        mujoco.mj_kinematics(self.ref_model, self.ref_data)
        return self.ref_data.xpos[self.ref_hat].copy(), self.ref_data.xmat[self.ref_hat].reshape(3, 3).copy()

    def foot_position(self) -> np.ndarray:
        """The SRL foot's site [m] (world)."""
        return self.data.site_xpos[self.foot_site].copy()

    def foot_jacobian(self) -> np.ndarray:
        """d(x, z of the SRL foot) / d(q2, q3), from MuJoCo (2, 2)."""
        mujoco.mj_jacSite(self.model, self.data, self._jac, None, self.foot_site)
        return self._jac[[0, 2]][:, self.srl.vadr]

    def pin_foot(self) -> None:
        """Pin the SRL foot where it is now (activates the brace)."""
        self.model.eq_data[self.brace, 3:6] = self.data.site_xpos[self.foot_site]
        self.data.eq_active[self.brace] = 1

    def release_foot(self) -> None:
        """Unpin the SRL foot (the brace off; the foot is free to lift)."""
        self.data.eq_active[self.brace] = 0

    def brace_force(self) -> tuple[float, float]:
        """(x, z) force [N] the floor applies to the pinned SRL foot through the brace in the last physics step
        (world frame; z > 0 pushes the foot up, z < 0 pulls it down); (0, 0) when unbraced. MuJoCo lists the
        equality rows first among the constraints; the pin's three rows are world x, y, z of the force on the
        foot's body."""
        d = self.data
        if not d.eq_active[self.brace]:
            return 0.0, 0.0
        ids = d.efc_id[: int(d.ne)].tolist()  # the few equality rows, as a list (cheaper than array ops here)
        if ids.count(self.brace) != 3:
            return 0.0, 0.0
        k = ids.index(self.brace)  # a connect constraint's three rows are consecutive
        f = d.efc_force
        return float(f[k]), float(f[k + 2])

    def grf_total(self) -> float:
        """Vertical ground reaction on the human's feet [N] (world -> shin, after ``mj_rnePostConstraint``)."""
        mujoco.mj_rnePostConstraint(self.model, self.data)
        return float(self.data.cfrc_int[self.shin][5])

    def inertia(self) -> np.ndarray:
        """The dense joint-space inertia (nv, nv) of the current step (``mj_fullM``; a buffer, overwritten by the
        next call)."""
        mujoco.mj_fullM(self.model, self.data, self._M)
        return self._M

    def unassisted_state(self) -> np.ndarray:
        """The human's joint positions, velocities and accelerations (9,): what the unassisted reference needs."""
        d, h = self.data, self.human
        return np.concatenate([d.qpos[h.qsl], d.qvel[h.vsl], d.qacc[h.vsl]])

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """Inverse dynamics of the human alone (chair, no SRL) along its actual motion (or a recorded
        ``unassisted_state``): the lumped ankle, knee, hip torques [N m] (the env shares them between the legs)."""
        s = self.unassisted_state() if state is None else np.asarray(state, float)
        r = self.ref_human
        qfrc = inverse_dynamics(self.ref_model, self.ref_data, r.qadr, r.vadr, s[0:3], s[3:6], s[6:9])
        return qfrc[r.vadr]


class SitToStandEnv(SRLEnv):
    """Sit-to-stand (Huo §IV-C-4/§IV-D) with the SRL in lower-limb mode braced on the floor.

    Sagittal model (`srl_gym.models.sts`): the human is Huo's triple inverted pendulum (shin, thigh, HAT;
    feet on the floor) on a chair of ``chair_height``; the SRL (design l1..l4, Table II motors) hangs from
    its waist pivot. The human is torque-driven: computed-torque PD tracking of the four-stage STS reference
    (`srl_gym.human_motion`; ``duration`` s), the lumped joint torque shared by the legs and each leg clipped to
    its MVC x strength (``strength`` = the impaired side's factor), so a weak human really cannot rise. Before
    seat-off the chair carries the thighs (``human_tracking_torque``).

    The first step *selects the contact* (bracing contact selection): ``action[0]`` in [-1, 1] sets the
    horizontal offset c of the SRL foot from the human's feet in ``contact_range`` (default [-0.5, 0.5] m);
    the leg is placed there by inverse kinematics and its foot pinned to the floor (a base plate; a weld
    would lock the chain, see `srl_gym.models.sts`). An unreachable c leaves the SRL unbraced. As in Huo §IV-E the
    foot is rigidly fixed to the plate, so the pin pulls as well as pushes (a leg that runs out of reach as the human
    rises holds the pelvis down: ``info["brace_force"]`` shows it); with ``brace_release_bw`` set, the foot only
    rests on the plate and lifts off once the pin would pull it down by more than that many body weights, unbraced
    for the rest of the episode (``info["brace_released"]``). Every later
    step, ``action[1:3]`` drive q2, q3 in the ``action_mode`` (`srl_gym.envs.actuation`): torques as fractions of the
    motors' peak torques (``"torque"``, default), joint set points in the joint ranges (``"joint_pd"``) or moves of
    the foot's goal in the pelvis frame's (x, z) (``"ee_delta"``); the motors never exceed their peak torques.

    ## Observation (float64, 19)
    | index | observation | unit |
    |---|---|---|
    | 0-2 | human ankle dorsiflexion, knee flexion, hip flexion | rad |
    | 3-5 | their velocities | rad/s |
    | 6-8 | their reference angles now | rad |
    | 9-10 | SRL q2, q3 (0 without the SRL) | rad |
    | 11-12 | their velocities | rad/s |
    | 13 | 1 while the SRL foot is pinned (braced) | - |
    | 14 | chosen contact offset c (0 before the choice) | m |
    | 15 | time / the reference's end time | - |
    | 16-17 | hip (x, z) | m |
    | 18 | whole-body CoM x relative to the feet | m |

    ## Reward
    ``reward_emg`` = -w_emg x mean EMG proxy of vastus lateralis (both legs); ``reward_power`` = -w_power x
    sum |tau_SRL qdot_SRL| / ``power_scale``; ``reward_success`` = +w_success while standing (knee < 15 deg, hip <
    20 deg flexion, CoM over the feet, after the reference has reached full stance).

    ## Starting state
    Seated on the chair at the reference's first posture + N(0, 0.5 deg) per joint (never into the seat); the SRL at
    q2 = q3 = 0, unbraced.

    ## Episode end
    Truncation at the registered limit (350 steps = 3.5 s); termination if the physics diverges.

    ## Info
    Reward terms, ``emg`` (vastus lateralis, rectus femoris, gluteus maximus per leg, with the SRL),
    ``tau_unassisted`` (each leg's ankle, knee, hip torques the same human needs without the SRL: inverse dynamics of
    the human-only model along the actual motion, shared between the legs as the human's own torque is; activations
    in ``episode_metrics``; with the default ``unassisted_emg="episode"`` the record ``unassisted_state`` instead,
    the torques computed from it in ``episode_metrics``; ``"step"`` adds ``emg_unassisted``), ``grf`` (vertical
    ground reaction of the feet, per leg [N]; the sagittal model halves the total), ``grf_peak`` per leg so far (of
    the 50 ms low-passed force), ``contact_c``, ``braced``, ``brace_force`` (the (x, z) force [N] the floor puts on
    the pinned foot; z < 0 pulls), ``brace_released`` (the foot lifted off under tension this episode),
    ``standing``, ``is_success`` (standing at this step),
    ``tau_h`` (lumped human torques), ``tau_r``, ``srl_power``.
    With ``emg_model="musculoskeletal"`` (`srl_gym.musculoskeletal`: static optimisation over MyoSuite's muscle
    geometry at the human's current angles, velocities for the force-velocity curve) ``emg`` holds that model's
    muscles of the papers' names; ``emg_q`` / ``emg_qd`` (the angles it was evaluated at) and ``emg_reserve`` (per
    joint, the torque the muscles could not produce [N m]) are added.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``design`` | ``None`` (Huo's optimum) | preset, 5-vector or `SRLDesign` |
    | ``human`` | ``None`` (healthy male) | human config name |
    | ``strength`` | ``None`` (the config's) | strength factor of the impaired side, (0, 1] |
    | ``chair_height`` | 0.43 | seat height [m], [0.2, 0.8] |
    | ``duration`` | 2.5 | reference rise time [s], [0.5, 10] |
    | ``contact_range`` | (-0.5, 0.5) | range of the contact offset c [m] |
    | ``brace_release_bw`` | ``None`` (fixed, Huo §IV-E) | pull [BW] at which a resting foot lifts off, [0, 10] |
    | ``emg_weight``, ``power_weight``, ``success_weight`` | 5, 0.05, 1 | reward weights (see Version history) |
    | ``power_scale`` | 100 | SRL power normaliser [W] |
    | ``human_bandwidth_hz`` | 3 | the human's tracking bandwidth |
    | ``frame_skip`` | 5 | physics steps (2 ms) per env step |
    | ``action_mode`` | ``"torque"`` | ``"torque"``, ``"joint_pd"``, ``"ee_delta"`` |
    | ``pd_bandwidth_hz``, ``pd_damping_ratio``, ``ee_step`` | 4, 1, 0.02 | position modes (`srl_gym.envs.actuation`) |
    | ``robot`` | ``"srl_huo2025"`` | SRL structure config |
    | ``with_srl`` | True | False: the same human without the SRL (actions ignored) |
    | ``unassisted_emg`` | ``"episode"`` | ``"episode"``, ``"torque"`` or ``"step"`` (see Info) |
    | ``emg_model`` | ``"torque_share"`` | EMG proxy: ``"torque_share"`` or ``"musculoskeletal"`` (see Info) |
    | ``render_mode``, ``width``, ``height``, ``camera_name`` | None, 480, 360, ``"side"`` | rendering |

    ## Version history
    - v0: initial version; the env-layer release kept v0's trajectories in torque mode and raised ``emg_weight`` to 5
      and lowered ``power_weight`` to 0.05 (issue #15's reward audit: with 1 and 0.1 the zero action out-scored the
      statics controller, 45.3 vs 40.5, because its power cost outweighed its vastus saving).
      The speed release (issue 17) computes the unassisted reference only when asked: by default ``info`` carries
      ``unassisted_state`` and ``episode_metrics`` computes the torques and activations from it (same values);
      ``unassisted_emg="torque"`` keeps the per-step ``tau_unassisted`` of before.
      2026-12-23: ``info["brace_force"]`` (the pin's force on the foot) and the option ``brace_release_bw`` (a foot
      resting on the plate, lifting off under tension); the default keeps the rigid fixation and every trajectory.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/SitToStand-v0"
    TAU_H_LABELS = ("ankle dorsiflexion", "knee flexion", "hip flexion")  # info["tau_h"], both legs [N m]
    NO_DEVICE_KWARGS = {"with_srl": False}  # the comparison of `srl_gym.evaluate`: the same human without the SRL
    MUSCULOSKELETAL = True  # emg_model="musculoskeletal" (MyoLeg) is available

    def __init__(self, design: SRLDesign | str | np.ndarray | list | None = None, human: str | None = None,
                 strength: float | None = None, chair_height: float = 0.43, duration: float = 2.5,
                 contact_range: tuple[float, float] = (-0.5, 0.5), emg_weight: float = 5.0, power_weight: float = 0.05,
                 success_weight: float = 1.0, power_scale: float = 100.0, human_bandwidth_hz: float = 3.0,
                 frame_skip: int = 5, render_mode: str | None = None, width: int = 480, height: int = 360,
                 camera_name: str = "side", robot: str = "srl_huo2025", with_srl: bool = True,
                 action_mode: str = "torque", pd_bandwidth_hz: float = 4.0, pd_damping_ratio: float = 1.0,
                 ee_step: float = 0.02, unassisted_emg: str = "episode",
                 emg_model: str = "torque_share", brace_release_bw: float | None = None):
        eid = self.env_id
        self._check_common(render_mode=render_mode, frame_skip=frame_skip, width=width, height=height,
                           camera_name=camera_name, action_mode=action_mode, unassisted_emg=unassisted_emg,
                           strength=strength, emg_model=emg_model)
        check_number(eid, "duration", duration, 0.5, 10.0)
        self.chair_height = check_number(eid, "chair_height", chair_height, 0.2, 0.8)
        self.brace_release_bw = (None if brace_release_bw is None
                                 else check_number(eid, "brace_release_bw", brace_release_bw, 0.0, 10.0))
        try:
            lo, hi = (float(v) for v in contact_range)
        except (TypeError, ValueError):
            raise ValueError(f"{eid}: contact_range must be two numbers (low, high) [m], got {contact_range!r}") \
                from None
        if not (np.isfinite([lo, hi]).all() and -1.0 <= lo < hi <= 1.0):
            raise ValueError(f"{eid}: contact_range must satisfy -1 <= low < high <= 1 m, got {contact_range!r}")
        self.w = {k: check_number(eid, f"{k}_weight", v, 0.0, 1e6)
                  for k, v in (("emg", emg_weight), ("power", power_weight), ("success", success_weight))}
        self.power_scale = check_number(eid, "power_scale", power_scale, 0.0, 1e6, low_open=True)
        self.w_h = 2 * np.pi * check_number(eid, "human_bandwidth_hz", human_bandwidth_hz, 0.0, 50.0, low_open=True)
        pd = (check_number(eid, "pd_bandwidth_hz", pd_bandwidth_hz, 0.0, 50.0, low_open=True),
              check_number(eid, "pd_damping_ratio", pd_damping_ratio, 0.0, 10.0, low_open=True),
              check_number(eid, "ee_step", ee_step, 0.0, 0.5, low_open=True))
        self.design = SRLDesign.coerce(design)
        overrides = {} if strength is None else {"strength_impaired": float(strength)}
        self.human = make_human(human, **overrides)
        self.structure = SRLStructure.load(robot)
        self.pend = sts_pendulum(self.human, self.structure)
        self.contact_range = (lo, hi)
        self.with_srl = bool(with_srl)
        self.motion = seated_on(sts_motion(), self.pend, self.chair_height, THIGH_RADIUS)
        sh, kn, ln = (a[0] for a in (self.motion.shank, self.motion.knee, self.motion.trunk_lean))
        seat_front = float(self.pend.joints(np.array(sh), np.array(kn), np.array(ln))["hip"][0]) + SEAT_AHEAD_OF_HIP
        model = build_sts_scene(self.human, self.design if self.with_srl else None, self.structure,
                                self.chair_height, seat_front)
        ref_model = build_sts_scene(self.human, None, self.structure, self.chair_height, seat_front)
        self.physics = SitToStandPhysics(model, ref_model, self.with_srl)
        p = self.physics
        if self.with_srl:
            foot = LowerLimbFoot(self.design, self.structure, self.human, p.srl) if action_mode == "ee_delta" else None
            self.actuation = SRLActuation(model, p.data, p.srl, action_mode, end_effector=foot, bandwidth_hz=pd[0],
                                          damping_ratio=pd[1], ee_step=pd[2],
                                          target_range=self.structure.joint_ranges()[[1, 2]], ee_leash=0.3)
        else:  # the human alone: actions are accepted and ignored
            self.actuation = None
        # per-leg strength limits (lower, upper) of the three anatomical joints [N m]
        self._limits = {}
        for side in SIDES:
            rows = []
            for j in EMG_JOINTS:
                tl = self.human.joints[j + SIDE_SUFFIX[side]].torque_limits
                rows.append([-tl[0], tl[1]])
            self._limits[side] = np.array(rows)
        joints = tuple(j + SIDE_SUFFIX[s] for s in SIDES for j in EMG_JOINTS)
        self.emg = EMGPair(self.human, joints, tuple(mu + SIDE_SUFFIX[s] for mu in MUSCLES for s in SIDES),
                           model=emg_model)
        self._vastus = [i for i, n in enumerate(self.emg.muscles) if n.startswith("vastus")]
        self.ref = sts_reference(self.motion, self.dt, duration=duration)
        heel = self.human.dims["foot_heel"]
        self.feet = (-heel, self.human.segments["foot_r"].length - heel)
        self.body_weight = p.weight
        self._setup(19, 3)

    # ---------------------------------------------------------------------------- accessors
    def strength_limits(self, side: str) -> np.ndarray:
        """(3, 2) lower, upper torque of ``side``'s ankle, knee, hip [N m] (MVC x strength)."""
        return self._limits[side].copy()

    def hip_position(self) -> np.ndarray:
        return self.physics.hip_position()

    def com_x(self) -> float:
        return self.physics.com_x()

    def reference_at(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference angles, velocities and accelerations of the lumped joints at step ``k``."""
        k = min(k, len(self.ref.q) - 1)
        return self.ref.q[k], self.ref.qd[k], self.ref.qdd[k]

    @property
    def time(self) -> float:
        return self.k * self.dt

    def seated_and_standing_hip_height(self) -> tuple[float, float]:
        """Hip height [m] at the seated start and in full stance (the reference's ends)."""
        pend, mo = self.pend, self.motion
        sh, kn, ln = (np.array(a[0]) for a in (mo.shank, mo.knee, mo.trunk_lean))
        z0 = float(pend.joints(sh, kn, ln)["hip"][1])
        z1 = float(pend.joints(np.array(0.0), np.array(0.0), np.array(0.0))["hip"][1])
        return z0, z1

    def contact_ik(self, c: float, posture: np.ndarray | None = None) -> np.ndarray | None:
        """(q2, q3) putting the SRL foot on the floor at x = c from the current posture, or from the lumped
        ``posture`` (ankle, knee, hip angles [rad]) of the human (IK in the pelvis (HAT) frame, knee-forward branch
        first), None if no branch reaches it within the structure's joint ranges. Changes nothing."""
        local = self._foot_targets(np.array([float(c)]), None if posture is None else np.asarray(posture)[None])[0]
        for branch in (-1, 1):
            q = srl_lower_ik(self.design, self.structure, self.human, local, branch=branch)[0]
            if np.isfinite(q).all():
                return q
        return None

    def _foot_targets(self, cs: np.ndarray, postures: np.ndarray | None) -> np.ndarray:
        """(postures or 1, contacts, 3) floor points x = c in the pelvis (HAT) frame at each lumped posture (None:
        the current one), in the SRL's sagittal plane."""
        ee = self.structure.end_effectors[self.structure.mode("lower").end_effector]
        target_w = np.stack([cs, np.zeros_like(cs), np.full_like(cs, ee.contact_offset)], -1)
        poses = [self.physics.pelvis_pose()] if postures is None else [self.physics.pelvis_pose_at(q)
                                                                        for q in postures]
        local = np.stack([(target_w - pos).dot(R) for pos, R in poses])  # R^T (p - pos) per row
        local[..., 1] = self.structure.mount_position(self.human)[1]
        return local

    def contact_reach(self, c: float, samples: int = 12) -> float:
        """How far into the rise a foot pinned at x = c now stays within the leg's reach: the fraction of
        ``samples`` reference postures, from this step's to the standing end of the reference, before the first
        one whose foot point the leg cannot reach (too far or too near for its links; the simulated joints have no
        range limits, so the structure's ranges only matter for the placement, as in ``contact_ik``); 1 = the whole
        rise, 0 = not placeable now. A rigidly fixed foot (the default, Huo §IV-E) that runs out of reach pulls the
        pelvis down (``info["brace_force"]`` < 0). Changes nothing."""
        return float(self.contact_reaches([c], samples)[0])

    def contact_reaches(self, cs, samples: int = 12) -> np.ndarray:
        """:meth:`contact_reach` of each contact in ``cs`` (one batched IK per check)."""
        check_number(self.env_id, "samples", samples, 1, 1000, integer=True)
        cs = np.asarray(cs, dtype=float).reshape(-1)
        n = len(cs)
        X = np.tile(self.design.to_vector(), (n, 1))
        now = self._foot_targets(cs, None)[0]
        placeable = np.zeros(n, dtype=bool)
        for branch in (-1, 1):
            placeable |= np.isfinite(srl_lower_ik(X, self.structure, self.human, now, branch=branch)).all(-1)
        ks = np.linspace(min(self.k, len(self.ref.q) - 1), len(self.ref.q) - 1, int(samples)).round().astype(int)
        rise = self._foot_targets(cs, self.ref.q[ks]).reshape(-1, 3)
        reach = np.isfinite(srl_lower_ik(np.tile(X, (len(ks), 1)), self.structure, self.human, rise,
                                         limits=False)).all(-1).reshape(len(ks), n)
        first_out = np.where(reach.all(0), len(ks), np.argmin(reach, axis=0))  # the first posture out of reach
        return np.where(placeable, first_out / len(ks), 0.0)

    def _place_srl(self, c: float) -> bool:
        """Put the SRL foot on the floor at x = c (``contact_ik``) and pin it; False if unreachable."""
        p = self.physics
        q = self.contact_ik(c)
        if q is None:
            return False
        p.data.qpos[p.srl.qadr] = q
        p.data.qvel[p.srl.vadr] = 0.0
        mujoco.mj_forward(p.model, p.data)
        p.pin_foot()
        return True

    # ---------------------------------------------------------------------------- episode
    def _reset_task(self, options: dict) -> dict:
        p = self.physics
        d = p.data
        mujoco.mj_resetData(p.model, d)
        q0 = self.ref.q[0] + self.np_random.normal(0.0, np.deg2rad(0.5), 3)
        q0[1] = max(q0[1], self.ref.q[0, 1])  # never into the seat
        d.qpos[p.human.qadr] = q0
        if self.with_srl:
            d.qpos[p.srl.qadr] = [0.0, 0.0]
            d.eq_active[p.brace] = 0
        mujoco.mj_forward(p.model, d)
        if self.actuation is not None:
            self.actuation.reset()
        self.k = 0
        self.contact_c = None
        self.braced = False
        self.brace_released = False
        self._brace_f = (0.0, 0.0)
        self._grf_f = None  # the filtered force per foot [N] and its largest value so far
        self._grf_max = 0.0
        return {"chair_height": self.chair_height, "seat_off_time": self.ref.seat_off_time}

    def _get_obs(self) -> np.ndarray:
        p = self.physics
        d, h, s = p.data, p.human, p.srl
        o = self._obs_buf  # filled in place (the SRL's entries stay zero without the SRL), returned as a copy
        o[0:3] = d.qpos[h.qsl]
        o[3:6] = d.qvel[h.vsl]
        o[6:9] = self.ref.q[min(self.k, len(self.ref.q) - 1)]
        if s is not None:
            o[9:11] = d.qpos[s.qsl]
            o[11:13] = d.qvel[s.vsl]
        o[13] = float(self.braced)
        o[14] = 0.0 if self.contact_c is None else self.contact_c
        o[15] = self.k * self._dt / self.ref.end_time
        hip = d.site_xpos[p.hip_site]
        o[16], o[17] = hip[0], hip[2]
        o[18] = d.subtree_com[p.shin, 0]
        return o.copy()

    def human_tracking_torque(self, k: int | None = None, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """The built-in human's lumped (both legs) ankle, knee, hip torques [N m], before the strength limits:
        computed-torque PD to the reference, tau = M (qdd_ref + w^2 e + 2 w de) + bias. Until seat-off the chair bears
        the thighs, so the knee and ankle only hold the posture (PD); their gravity and inertia terms blend in over
        the 0.2 s before seat-off. Support from the SRL shows up as a small tracking deviation that lowers the human's
        torque by the SRL's share. ``k`` (default: the current step) picks the reference sample and the seat-off
        blend, ``ref_offset`` [rad] shifts the reference angles (the delayed and noisy scripted humans of
        `srl_gym.multiagent.humans`)."""
        p = self.physics
        d = p.data
        k = self.k if k is None else int(k)
        q_ref, qd_ref, qdd_ref = self.reference_at(k)
        if ref_offset is not None:
            q_ref = q_ref + ref_offset
        w = self.w_h
        blend = min(max((k * self._dt - self.ref.seat_off_time + 0.2) / 0.2, 0.0), 1.0)
        # seated (blend < 1): the knee and ankle (the first two joints) only hold the posture, gains x SEATED_GAIN
        tau = np.empty(len(q_ref))
        computed_torque_pd(p.inertia(), p.human_v0, p.human_q0, d.qpos, d.qvel, d.qfrc_bias, d.qfrc_passive,
                           q_ref, qd_ref, qdd_ref, w, 2, w * SEATED_GAIN**0.5, blend, tau)
        return tau

    def split_legs(self, tau: np.ndarray) -> np.ndarray:
        """Lumped torques -> each leg's (2, 3): right, left, within its strength (`split_sides_into`)."""
        out = np.empty((2, len(tau)))
        split_sides_into(np.asarray(tau, dtype=np.float64), self._limits["right"], self._limits["left"], MAX_SHARE,
                         out)
        return out

    def _control(self, a: np.ndarray, human_torque: np.ndarray | None = None) -> None:
        """``human_torque`` (the lumped ankle, knee, hip torques of both legs [N m]) replaces the built-in reference
        tracking for this step; it is shared between the legs and clipped to each leg's strength as the built-in one
        is (the human agent of `srl_gym.multiagent` drives the same env this way)."""
        p = self.physics
        if self.contact_c is None:  # phase 1: bracing contact selection
            lo, hi = self.contact_range
            self.contact_c = float(lo + (clip(a[0], -1, 1) + 1) / 2 * (hi - lo))
            self.braced = self.with_srl and self._place_srl(self.contact_c)
            if self.braced:
                self.actuation.reset()
        legs = self.split_legs(self.human_tracking_torque() if human_torque is None
                               else np.asarray(human_torque, float))
        self._legs_now = legs
        self._tau_h = legs[0] + legs[1]
        p.data.ctrl[p.human.asl] = self._tau_h
        if self.with_srl:
            if self.braced:
                self.actuation.apply(a[1:3])
            else:
                self.actuation.apply_zero()

    def _after_step(self) -> None:
        self.k += 1
        if self.braced:  # a foot resting on its plate (brace_release_bw set) lifts off under tension
            self._brace_f = f = self.physics.brace_force()
            if self.brace_release_bw is not None and f[1] < -self.brace_release_bw * self.body_weight:
                self.physics.release_foot()
                self.braced = False
                self.brace_released = True
        else:
            self._brace_f = (0.0, 0.0)

    def _effort_torque(self) -> np.ndarray:
        return self._leg_vector(self._legs_now)

    def _effort_posture(self) -> tuple[np.ndarray, np.ndarray]:
        """Both legs at the lumped ankle, knee, hip angles (the sagittal model's legs move together)."""
        h = self.physics.human
        q, qd = h.q, h.qd
        return np.concatenate((q, q)), np.concatenate((qd, qd))

    def _leg_vector(self, legs: np.ndarray) -> np.ndarray:
        """The (2, 3) right, left leg torques as the EMG pair's joint vector (right then left)."""
        return legs.reshape(-1)

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        p = self.physics
        d = p.data
        act = self._act
        q = d.qpos[p.human.qsl]
        t = self.k * self._dt
        self.standing = bool(t >= self.ref.end_time and q[1] < STAND_KNEE and q[2] < STAND_HIP
                             and self.feet[0] <= p.com_x() <= self.feet[1])
        if self.with_srl:  # sum of |torque x velocity| over the SRL's joints, in scalars (a few joints)
            s = p.srl
            self.power = 0.0
            for tq, qd in zip(d.actuator_force[s.asl].tolist(), d.qvel[s.vsl].tolist()):
                self.power += abs(tq * qd)
        else:
            self.power = 0.0
        a = act.tolist()
        vastus = 0.0
        for i in self._vastus:  # the vastus groups' activations added in order (as numpy's sum of a few)
            vastus += a[i]
        terms = {"reward_emg": -self.w["emg"] * vastus / len(self._vastus),
                 "reward_power": -self.w["power"] * self.power / self.power_scale,
                 "reward_success": self.w["success"] * float(self.standing)}
        return sum_terms(terms), terms

    def _get_info(self) -> dict:
        p = self.physics
        g = 0.5 * p.grf_total()  # world -> shin: the feet's vertical reaction; symmetric legs: each foot carries half
        # peaks of the 50 ms low-passed force (a force plate's filtered signal; contact impulses do not count)
        a_f = self._dt / (GRF_FILTER_S + self._dt)
        self._grf_f = g if self._grf_f is None else self._grf_f + a_f * (g - self._grf_f)
        if self._grf_f > self._grf_max:
            self._grf_max = self._grf_f
        return {"grf": {"right": g, "left": g}, "grf_peak": {"right": self._grf_max, "left": self._grf_max},
                "contact_c": self.contact_c, "braced": self.braced, "brace_force": np.array(self._brace_f),
                "brace_released": self.brace_released, "standing": self.standing,
                "is_success": self.standing, "tau_h": self._tau_h,
                "tau_r": p.srl.torque if self.with_srl else np.zeros(0), "srl_power": self.power}

    @property
    def grf_peak(self) -> np.ndarray:
        """Each foot's peak low-passed vertical ground reaction so far this episode [N] (right, left)."""
        return np.full(2, self._grf_max)

    def unassisted_state(self) -> np.ndarray:
        return self.physics.unassisted_state()

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """Each leg's ankle, knee, hip torques without the SRL [N m] (inverse dynamics of the human alone, shared
        between the legs as the human's own torque is)."""
        return self._leg_vector(self.split_legs(self.physics.unassisted_torque(state)))

    def step(self, action, human_torque: np.ndarray | None = None):
        """Gymnasium step; ``human_torque`` as in ``_control``."""
        return super().step(action, human_torque=human_torque)

    def episode_metrics(self, infos: list[dict]) -> dict:
        out = super().episode_metrics(infos)
        if infos and "grf_peak" in infos[-1]:
            out["grf_peak"] = dict(infos[-1]["grf_peak"])
        return out
