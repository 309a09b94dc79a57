"""``srl_gym/GaitFollow-v0``: the lower-limb SRL walks beside a human on a treadmill, following one leg."""

from __future__ import annotations

import mujoco
import numpy as np

from srl_gym.design import SRLDesign
from srl_gym.envs.actuation import SRLActuation
from srl_gym.envs.base import EMGPair, SRLEnv, check_number, sum_terms
from srl_gym.envs.contact_kernels import floor_contact_sums
from srl_gym.envs.human_kernels import gait_human_torque, nearest_grid_index
from srl_gym.envs.physics import JointGroup, Physics
from srl_gym.envs.sit_to_stand import LowerLimbFoot
from srl_gym.fastmath import clip, norm
from srl_gym.human import SIDE_SUFFIX, SIDES, make_human
from srl_gym.human_motion import FourierSeries, GaitLeg, gait_reference, stacked_values
from srl_gym.kinematics import srl_chain, srl_lower_ik
from srl_gym.models.gait import LEG_DOFS, build_gait_scene, leg_joint_names
from srl_gym.robot import SRLStructure

HUMAN_JOINTS = leg_joint_names()
SRL_JOINTS = ("srl/q2", "srl/q3")
MUSCLES = ("soleus", "medial_gastrocnemius")  # Huo §IV-D: the calf muscles measured in the walking task
GAITS = {"two_point": 0.0, "third_leg": 0.5}  # phase offset of the SRL from the followed leg
LOAD_RAMP = 0.06  # phase over which a leg takes / gives up its load share at heel strike / before toe-off
CONTACT_BW = 0.01  # a foot is in contact above this fraction of body weight
COP_MIN_BW = 0.1  # CoP samples only while the feet carry at least this fraction of body weight
COP_SKIP_S = 1.0  # the first second (start-up transient) is left out of the CoP metrics
CHI2_95_2DOF = 5.991464547107979  # chi-square quantile, 2 degrees of freedom, p = 0.95
REPLAY_PRESS = 0.01  # the replay path runs this far below the belt in stance [m]
REPLAY_HARMONICS = 4  # Fourier terms of the replay trajectory
ROLL_END = 0.85  # the support point reaches this fraction of the sole length (from the heel) at toe-off
GRF_FILTER_S = 0.05  # time constant of the low-pass filter before taking GRF peaks [s] (as SitToStand)
FALL_DROP = 0.15  # the human has fallen when the pelvis is this far below its lowest reference height [m]


def cop_sway(ap: np.ndarray, ml: np.ndarray) -> dict[str, float]:
    """95 % confidence-ellipse area and the AP / ML standard deviations of a centre-of-pressure trace.

    Area = pi chi2_{2,0.95} sqrt(det Sigma) (the chi-square ellipse Schubert & Kirchner recommend, Huo ref. [56])
    in cm^2; deviations in mm."""
    ap, ml = np.asarray(ap, float), np.asarray(ml, float)
    if len(ap) < 3:
        return {"ellipse_area_cm2": float("nan"), "ml_sd_mm": float("nan"), "ap_sd_mm": float("nan")}
    cov = np.cov(np.stack([ap, ml]))
    area = np.pi * CHI2_95_2DOF * np.sqrt(max(np.linalg.det(cov), 0.0))
    return {"ellipse_area_cm2": float(area * 1e4), "ml_sd_mm": float(1000 * np.std(ml)),
            "ap_sd_mm": float(1000 * np.std(ap))}


class CoPStats:
    """Running sums of a CoP trace, so that :func:`cop_sway` of the episode so far costs O(1) per step."""

    def __init__(self):
        self.n = 0
        self.s = [0.0, 0.0]  # sum ap, ml
        self.ss = [0.0, 0.0, 0.0]  # sum ap^2, ml^2, ap ml

    def add(self, ap: float, ml: float) -> None:
        self.n += 1
        s, ss = self.s, self.ss
        s[0] += ap
        s[1] += ml
        ss[0] += ap * ap
        ss[1] += ml * ml
        ss[2] += ap * ml

    def sway(self) -> dict[str, float]:
        """The same numbers as ``cop_sway`` of the samples added (population SDs, sample covariance)."""
        n = self.n
        ma, mm = self.s[0] / n, self.s[1] / n
        va, vm, cam = self.ss[0] / n - ma * ma, self.ss[1] / n - mm * mm, self.ss[2] / n - ma * mm
        f = n / (n - 1)  # np.cov's unbiased covariance
        det = max((va * vm - cam * cam) * f * f, 0.0)
        return {"ellipse_area_cm2": float(np.pi * CHI2_95_2DOF * np.sqrt(det) * 1e4),
                "ml_sd_mm": float(1000 * np.sqrt(max(vm, 0.0))), "ap_sd_mm": float(1000 * np.sqrt(max(va, 0.0)))}


def stance_load(p, on: float, off: float) -> np.ndarray:
    """Share of a leg in the body's support over its gait phase: 0 -> 1 over ``LOAD_RAMP`` after the reference
    heel strike ``on``, 1 in single support, 1 -> 0 over ``LOAD_RAMP`` before toe-off ``off`` (the double-support
    transfers)."""
    p = np.mod(np.asarray(p, float), 1.0)
    return clip(np.minimum((p - on) / LOAD_RAMP, (off - p) / LOAD_RAMP), 0.0, 1.0)


class PhaseEstimator:
    """Gait phase of a leg as the nearest point of the reference limit cycle in the (hip, knee) angle and
    velocity space (velocities x T / 2 pi, each feature divided by its spread over the cycle): equal to the
    reference phase when the leg tracks its reference exactly, and unambiguous where one angle alone pauses
    (the hip at the end of swing)."""

    def __init__(self, hip: FourierSeries, knee: FourierSeries, stride_time: float, n: int = 400):
        self.p = np.arange(n) / n
        tau = stride_time / (2 * np.pi)
        self.scale = 1.0 / tau
        f = np.stack([hip(self.p), knee(self.p), hip(self.p, 1) / (2 * np.pi), knee(self.p, 1) / (2 * np.pi)], 1)
        self.std = f.std(0)
        self.grid = f / self.std
        self._half_sq = 0.5 * (self.grid**2).sum(1)
        self._w = 1.0 / (np.array([1.0, 1.0, self.scale, self.scale]) * self.std)

    def index(self, angles: np.ndarray, velocities: np.ndarray) -> int:
        """The nearest grid point's index: argmin ||g - x||^2 = argmin (||g||^2 / 2 - g . x)
        (`nearest_grid_index`)."""
        return nearest_grid_index(self.grid, self._half_sq, angles, velocities, self._w)

    def __call__(self, angles: np.ndarray, velocities: np.ndarray) -> float:
        """The phase of the nearest grid point."""
        return float(self.p[self.index(angles, velocities)])


def wrap_phase(d) -> np.ndarray:
    """Phase difference wrapped to [-0.5, 0.5)."""
    return np.mod(np.asarray(d, float) + 0.5, 1.0) - 0.5




class GaitPhysics(Physics):
    """The treadmill scene (`srl_gym.models.gait`): the harnessed human (walking direction driven at the belt speed,
    vertical free) with two 3-DoF legs, the lower-limb SRL beside it (None without it), and the same scene without the
    SRL for the unassisted reference."""

    def __init__(self, model: mujoco.MjModel, ref_model: mujoco.MjModel, with_srl: bool, leg: GaitLeg):
        super().__init__(model)
        m, d = self.model, self.data
        self.human = JointGroup(m, d, HUMAN_JOINTS)
        self.srl = JointGroup(m, d, SRL_JOINTS) if with_srl else None
        self.ix = self._indices(m, with_srl)
        self.ref_model, self.ref_data = ref_model, mujoco.MjData(ref_model)
        self.ref_ix = self._indices(ref_model, False)
        self.leg = leg
        self._jac = np.zeros((3, m.nv))
        self._jac_ref = np.zeros((3, ref_model.nv))
        # the legs' and the pelvis's (tx, tz) addresses in the scene and in the human-only scene
        self._qv_all, self._qv_ref = (
            (np.concatenate([x["q"], [x["tx"], x["tz"]]]), np.concatenate([x["v"], [x["vx"], x["vz"]]]))
            for x in (self.ix, self.ref_ix))
        q, v = self._qv_all  # the same entries as rows of (qpos, qvel, qacc, the feet's forces): one gather
        self._state_rows = np.concatenate([q, m.nq + v, m.nq + m.nv + v, m.nq + 2 * m.nv + np.arange(2)])
        self._M = np.zeros((m.nv, m.nv))
        self.human_q0, self.human_v0 = self.human.first_addresses()
        self.foot_bodies = np.array(self.ix["foot_bodies"], dtype=np.int64)
        self._feet = np.array(self.ix["feet"], dtype=np.int64)
        self._other_foot = int(self.ix.get("sfoot", -1))
        self._pyramidal = bool(m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL)
        self.leg_joints = np.array([m.dof_jntid[v] for v in self.ix["v"]], dtype=np.int64)  # hinges, dof order

    @staticmethod
    def _indices(m, with_srl: bool) -> dict:
        ix = {"q": np.array([m.joint(n).qposadr[0] for n in HUMAN_JOINTS]),
              "v": np.array([m.joint(n).dofadr[0] for n in HUMAN_JOINTS]),
              "tx": m.joint("human/tx").qposadr[0], "tz": m.joint("human/tz").qposadr[0],
              "vx": m.joint("human/tx").dofadr[0], "vz": m.joint("human/tz").dofadr[0],
              "tread": m.actuator("human/treadmill").id, "hip": m.site("human/hip").id,
              "feet": [m.geom(f"human/foot{SIDE_SUFFIX[s]}_geom").id for s in SIDES],
              "foot_bodies": [m.body(f"human/foot{SIDE_SUFFIX[s]}").id for s in SIDES],
              "floor": m.geom("floor").id}
        if with_srl:
            ix.update(sfoot=m.geom("srl/foot_geom").id, ssite=m.site("srl/foot").id)
        return ix

    def hip_xz(self) -> np.ndarray:
        """The human's hip joint (x, z) [m] (world)."""
        return self.data.site_xpos[self.ix["hip"]][[0, 2]]

    def pelvis_height(self) -> tuple[float, float]:
        """Pelvis height [m] and vertical velocity [m/s]."""
        return float(self.data.qpos[self.ix["tz"]]), float(self.data.qvel[self.ix["vz"]])

    def srl_foot(self) -> np.ndarray:
        """The SRL foot's site [m] (world)."""
        return self.data.site_xpos[self.ix["ssite"]].copy()

    def srl_foot_body(self) -> int:
        return int(self.model.site_bodyid[self.ix["ssite"]])

    def point_jacobian(self, point: np.ndarray, body: int) -> np.ndarray:
        """(3, nv) translational Jacobian of a point attached to ``body`` (``mj_jac``)."""
        mujoco.mj_jac(self.model, self.data, self._jac, None, point, body)
        return self._jac.copy()

    def inertia(self) -> np.ndarray:
        """The dense joint-space inertia (nv, nv) of the current step (``mj_fullM``; a buffer, overwritten by the
        next call)."""
        mujoco.mj_fullM(self.model, self.data, self._M)
        return self._M

    def contacts(self) -> dict:
        """Vertical contact force and centre of pressure of each human foot (and their force x CoP ``moment``) and
        the SRL foot's vertical force (`srl_gym.envs.contact_kernels.floor_contact_sums`: the normal forces as
        ``mj_contactForce`` decodes them)."""
        d = self.data
        con = d.contact
        out = np.empty(11)
        floor_contact_sums(d.ncon, con.geom, con.frame, con.pos, con.dim, con.efc_address, d.efc_force,
                           self._pyramidal, self.ix["floor"], self._feet, self._other_foot, out)
        return {"force": out[0:2], "cop": out[7:11].reshape(2, 2), "srl": float(out[6]),
                "moment": out[2:6].reshape(2, 2)}

    def unassisted_state(self, contacts: dict | None = None) -> np.ndarray:
        """What the unassisted reference needs of this step (26,): the legs' and the pelvis's (tx, tz) positions,
        velocities and accelerations and the human feet's vertical ground reactions."""
        d = self.data
        return np.concatenate((d.qpos, d.qvel, d.qacc, (contacts or self.contacts())["force"]))[self._state_rows]

    def unassisted_torque(self, contacts: dict | None = None, state: np.ndarray | None = None) -> np.ndarray:
        """The six leg torques the same human needs for the same motion without the SRL [N m]: inverse dynamics of
        the human-only scene along the actual motion (legs, pelvis height and belt), where the vertical force the
        unactuated pelvis height then lacks is carried by the stance feet, shared by their measured ground
        reactions, through the feet's translational Jacobians (the belt takes the horizontal)."""
        rm, rd, rx = self.ref_model, self.ref_data, self.ref_ix
        s = self.unassisted_state(contacts) if state is None else np.asarray(state, float)
        q, v = self._qv_ref
        rd.qpos[q], rd.qvel[v], rd.qacc[v] = s[0:8], s[8:16], s[16:24]
        mujoco.mj_inverse(rm, rd)
        qf = rd.qfrc_inverse - rd.qfrc_passive
        tau = qf[rx["v"]].copy()
        residual = float(qf[rx["vz"]])  # vertical force on the pelvis the human-only model lacks [N]
        force = s[24:26]
        if residual > 0 and force.sum() > 0:
            share = force / force.sum()
            for k in range(2):
                if share[k] == 0:
                    continue
                body = rx["foot_bodies"][k]
                mujoco.mj_jac(rm, rd, self._jac_ref, None, rd.xipos[body], body)
                cols = rx["v"][3 * k : 3 * k + 3]
                tau[3 * k : 3 * k + 3] -= self._jac_ref[2, cols] * residual * share[k]
        return tau


class GaitFollowEnv(SRLEnv):
    """Treadmill walking (Huo §IV-D, WFL) with the SRL in lower-limb mode following one of the human's legs.

    Sagittal model (`srl_gym.models.gait`): the human's upright HAT rides the treadmill harness (walking
    direction driven at the belt speed, vertical free); each leg (hip, knee, ankle) is torque-driven by the
    scripted human: computed-torque PD tracking of the normative gait reference (`srl_gym.human_motion`,
    Fourier series of Perry & Burnfield's phase-boundary angles) plus the body-weight support of the stance
    legs, -J^T F (F shared by the stance legs by their phase; what the SRL's foot carries is subtracted, so
    the human feels its support), each leg clipped to its MVC x strength. A weak leg really collapses: the
    episode terminates when the pelvis drops ``FALL_DROP`` below its lowest reference height.

    The SRL (design l1..l4, Table II motors) follows ``follow`` (default: the leg opposite its mount, a
    two-point pattern) in phase (``gait="two_point"``, Huo's WFL) or half a cycle behind (``"third_leg"``).
    ``action`` drives q2, q3 in the ``action_mode`` (`srl_gym.envs.actuation`): torques as fractions of the motors'
    peak torques (``"torque"``, default), joint set points inside the joint ranges (``"joint_pd"``) or moves of the
    foot's goal in the pelvis frame's (x, z) (``"ee_delta"``).

    ## Observation (float64, 25)
    human leg angles (hip, knee, ankle; right then left) and velocities; pelvis height and vertical velocity;
    SRL q2, q3 and velocities; sin/cos of the followed leg's estimated gait phase (phase portrait of its hip);
    SRL foot (x, z) and the followed leg's sole point (x, z) relative to the hip joint [m]; SRL foot contact.

    ## Reward
    ``reward_track`` = -w x |SRL foot - its replay path at the followed leg's estimated phase (+ offset)| /
    ``track_scale``; ``reward_phase`` = w cos(2 pi phase error); ``reward_contact`` = w when the SRL foot is in
    contact exactly in the target's stance; ``reward_support`` = w min(SRL vertical GRF / (``support_bw`` x body
    weight), 1) in stance; ``reward_emg`` = -w x mean EMG proxy of soleus and medial gastrocnemius (both legs).

    ## Starting state
    A uniform random phase of the right leg's gait clock (``reset(options={"phase": p})`` sets it), the legs on the
    reference there + N(0, 0.5 deg), the pelvis 3 mm above its reference height, moving with the belt; the SRL on its
    replay trajectory at the target phase.

    ## Episode end
    Truncation at the registered limit (1000 steps = 10 s, about 7 strides); termination on a fall or if the
    physics diverges. ``info``: reward terms, ``emg``/``emg_unassisted`` per muscle and leg, ``grf`` (each
    human foot's vertical GRF [N]) and ``grf_peak`` (of the 50 ms low-passed force), ``srl_grf``, ``cop``
    (x: AP relative to the hip, y: ML) and
    ``cop_metrics`` of the episode so far (95 % ellipse area, ML and AP deviation; None before the first
    samples), ``phase`` (followed leg,
    estimated), ``phase_error``, ``stance_overlap`` (fraction of steps whose SRL contact matches the followed
    foot's contact, shifted by the offset), ``fallen``, ``is_success`` (not fallen and overlap >= 0.8; without
    the SRL: not fallen), ``tau_h`` (six leg torques), ``tau_r``, ``tau_unassisted`` (the six leg torques the same
    human needs without the SRL: inverse dynamics of the human-only model along the actual motion, the vertical
    support the model's root then lacks carried by the stance feet in proportion to their ground reactions;
    with ``unassisted_emg="torque"`` or ``"step"``; by default the record ``unassisted_state`` they are computed from
    in ``episode_metrics``, together with their activations; ``"step"`` adds ``emg_unassisted`` every step).
    With ``emg_model="musculoskeletal"`` (`srl_gym.musculoskeletal`: static optimisation over MyoSuite's muscle
    geometry at the human's current angles, velocities for the force-velocity curve) ``emg`` holds that model's
    muscles of the papers' names; ``emg_q`` / ``emg_qd`` (the angles it was evaluated at) and ``emg_reserve`` (per
    joint, the torque the muscles could not produce [N m]) are added.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``design``, ``human``, ``strength`` | optimum, healthy male, config | as SitToStand-v0 |
    | ``follow`` | the leg opposite the mount | ``"right"`` or ``"left"`` |
    | ``gait`` | ``"two_point"`` | ``"two_point"`` (in phase) or ``"third_leg"`` (half a cycle behind) |
    | ``speed_kmh``, ``stride_time`` | 2.0, config | belt speed [km/h], stride time [s] |
    | ``track_weight``, ``phase_weight``, ``contact_weight`` | 0.25, 0.5, 2 | reward weights |
    | ``support_weight``, ``emg_weight`` | 0.5, 1 | reward weights |
    | ``track_scale`` | 0.1 | tracking error normaliser [m] |
    | ``support_bw`` | 0.2 | SRL load (fraction of body weight) for the full support reward |
    | ``human_bandwidth_hz`` | 3 | the human's tracking bandwidth |
    | ``frame_skip`` | 5 | physics steps (2 ms) per env step |
    | ``action_mode`` | ``"torque"`` | ``"torque"``, ``"joint_pd"``, ``"ee_delta"`` |
    | ``pd_bandwidth_hz``, ``pd_damping_ratio``, ``ee_step`` | 4, 1, 0.02 | position modes |
    | ``robot`` | ``"srl_huo2025"`` | SRL structure config |
    | ``with_srl`` | True | False: the same human without the SRL |
    | ``unassisted_emg`` | ``"episode"`` | ``"episode"``, ``"torque"`` or ``"step"`` (see Info) |
    | ``emg_model`` | ``"torque_share"`` | EMG proxy: ``"torque_share"`` or ``"musculoskeletal"`` (see Info) |
    | ``render_mode``, ``width``, ``height``, ``camera_name`` | None, 480, 360, ``"side"`` | rendering |

    ## Version history
    - v0: initial version; the env-layer release changed ``info["emg_unassisted"]`` to inverse dynamics of the human
      alone (it was the built-in controller run on a human-only model) and kept the trajectories; issue #15's
      reward audit set ``track_weight`` 1 -> 0.25 and ``contact_weight`` 0.5 -> 2: a BC + PPO policy that tracked the
      replay path more closely but matched the stance less (overlap 0.77, success 0.1) out-scored the replay agent
      (overlap 0.86, success 1.0) by 411 to 113; now a step of matched stance (2) outweighs what tracking and phase
      can gain per step (at most ~1), so the return ranks policies by the overlap the task scores.
      The speed release (issue 17) computes the unassisted reference only when asked: by default ``info`` carries
      ``unassisted_state`` and ``episode_metrics`` computes the torques and activations from it (same values);
      ``unassisted_emg="torque"`` keeps the per-step ``tau_unassisted`` of before.
    """


    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/GaitFollow-v0"
    MUSCULOSKELETAL = True
    TAU_H_LABELS = tuple(f"{j.split('_')[0]} {s}" for s in ("right", "left") for j in LEG_DOFS)
    NO_DEVICE_KWARGS = {"with_srl": False}
    RESET_OPTIONS = ("phase",)
    SUCCESS_OVERLAP = 0.8

    def __init__(self, design: SRLDesign | str | np.ndarray | list | None = None, human: str | None = None,
                 strength: float | None = None, follow: str | None = None, gait: str = "two_point",
                 speed_kmh: float | None = None, stride_time: float | None = None, track_weight: float = 0.25,
                 phase_weight: float = 0.5, contact_weight: float = 2.0, support_weight: float = 0.5,
                 emg_weight: float = 1.0, track_scale: float = 0.1, support_bw: float = 0.2,
                 human_bandwidth_hz: float = 3.0, frame_skip: int = 5, render_mode: str | None = None,
                 width: int = 480, height: int = 360, camera_name: str = "side", robot: str = "srl_huo2025",
                 with_srl: bool = True, action_mode: str = "torque", pd_bandwidth_hz: float = 4.0,
                 pd_damping_ratio: float = 1.0, ee_step: float = 0.02, unassisted_emg: str = "episode",
                 emg_model: str = "torque_share"):
        eid = self.env_id
        self._check_common(render_mode=render_mode, frame_skip=frame_skip, width=width, height=height,
                           camera_name=camera_name, action_mode=action_mode, unassisted_emg=unassisted_emg,
                           strength=strength, emg_model=emg_model)
        if gait not in GAITS:
            raise ValueError(f"{eid}: gait must be one of {list(GAITS)}, got {gait!r}")
        if follow is not None and follow not in SIDES:
            raise ValueError(f"{eid}: follow must be one of {list(SIDES)} or None, got {follow!r}")
        self.w = {k: check_number(eid, f"{k}_weight", v, 0.0, 1e6)
                  for k, v in (("track", track_weight), ("phase", phase_weight), ("contact", contact_weight),
                               ("support", support_weight), ("emg", emg_weight))}
        self.track_scale = check_number(eid, "track_scale", track_scale, 0.0, 10.0, low_open=True)
        self.support_bw = check_number(eid, "support_bw", support_bw, 0.0, 5.0, low_open=True)
        self.w_h = 2 * np.pi * check_number(eid, "human_bandwidth_hz", human_bandwidth_hz, 0.0, 50.0, low_open=True)
        pd = (check_number(eid, "pd_bandwidth_hz", pd_bandwidth_hz, 0.0, 50.0, low_open=True),
              check_number(eid, "pd_damping_ratio", pd_damping_ratio, 0.0, 10.0, low_open=True),
              check_number(eid, "ee_step", ee_step, 0.0, 0.5, low_open=True))
        self.design = SRLDesign.coerce(design)
        overrides = {} if strength is None else {"strength_impaired": float(strength)}
        self.human = make_human(human, **overrides)
        self.structure = SRLStructure.load(robot)
        self.with_srl = bool(with_srl)
        mount = self.human.config.impaired_side
        self.follow = follow or ("left" if mount == "right" else "right")
        self.gait, self.offset = gait, GAITS[gait]
        self.leg = GaitLeg.of(self.human)
        self.ref = gait_reference(self.leg, speed_kmh=speed_kmh, stride_time=stride_time)
        model = build_gait_scene(self.human, self.design if self.with_srl else None, self.structure)
        ref_model = build_gait_scene(self.human, None, self.structure)
        self.physics = GaitPhysics(model, ref_model, self.with_srl, self.leg)
        p = self.physics
        self._limits = np.array([[-self.human.joints[n.split("/")[1]].torque_limits[0],
                                  self.human.joints[n.split("/")[1]].torque_limits[1]] for n in HUMAN_JOINTS])
        self.emg = EMGPair(self.human, tuple(n.split("/")[1] for n in HUMAN_JOINTS),
                           tuple(mu + SIDE_SUFFIX[s] for mu in MUSCLES for s in SIDES), model=emg_model)
        self.w_z = 2 * np.pi * 2.0
        self._mass, self._ref_mass = p.mass, float(ref_model.body_mass.sum())
        self.body_weight = p.weight
        self.human_weight = self._ref_mass * p.gravity
        self._fall_z = float(self.ref.pelvis_z(np.linspace(0, 1, 200)).min()) - FALL_DROP
        fi = self._follow_index = SIDES.index(self.follow)
        self._follow_cols = np.arange(3 * fi, 3 * fi + 3)
        self.phase_estimator = PhaseEstimator(self.ref.joints[0], self.ref.joints[1], self.ref.stride_time)
        self._support_prm = np.array([self.w_h, self.w_z, self._mass, p.gravity, self.ref.contact_on,
                                      self.ref.contact_off, LOAD_RAMP, CONTACT_BW * self._mass * p.gravity,
                                      self.leg.heel, self.leg.foot, self.leg.ankle_height, ROLL_END])
        if self.with_srl:
            self._build_replay()
            foot = LowerLimbFoot(self.design, self.structure, self.human, p.srl) if action_mode == "ee_delta" else None
            self.actuation = SRLActuation(model, p.data, p.srl, action_mode, end_effector=foot, bandwidth_hz=pd[0],
                                          damping_ratio=pd[1], ee_step=pd[2],
                                          target_range=self.structure.joint_ranges()[[1, 2]])
        else:
            self.actuation = None
        self._build_phase_tables()
        self._sole_below_ankle = np.array([0.0, -self.leg.ankle_height])
        self._track_buf = np.zeros(2)
        self._replay_w = np.ones(2)
        h, c = p.human, self._follow_cols[:2]  # the followed leg's hip and knee (consecutive joints)
        self._follow_hip_knee = (slice(int(h.qadr[c[0]]), int(h.qadr[c[1]]) + 1),
                                 slice(int(h.vadr[c[0]]), int(h.vadr[c[1]]) + 1))
        if not (np.diff(h.qadr[c]) == 1).all() or not (np.diff(h.vadr[c]) == 1).all():
            raise RuntimeError("the followed leg's hip and knee must be consecutive joints")
        self._hip_site, self._srl_site = p.ix["hip"], p.ix.get("ssite")
        self._setup(25, 2)

    # ---------------------------------------------------------------------------- accessors
    def strength_limits(self) -> np.ndarray:
        """(6, 2) lower, upper torque of the six leg joints (right hip, knee, ankle, then left) [N m]."""
        return self._limits.copy()

    @property
    def grf_peak(self) -> np.ndarray:
        """Each foot's peak low-passed vertical ground reaction so far this episode [N] (right, left)."""
        return np.array(self._grf_peak)

    @property
    def contacts(self) -> dict:
        """Vertical GRF and CoP of each human foot and the SRL foot's vertical GRF at the current step."""
        return self._contact_state

    def _build_replay(self, n: int = 240) -> None:
        """The gait-replay trajectory (Huo's offline reference): the followed foot's path relative to the hip - x
        under its ankle, z its lowest sole point (the SRL's point foot stays down while the human's foot rolls
        onto its toe), ``REPLAY_PRESS`` below the belt in stance so the foot bears load - moved to the SRL's
        mount side and lifted by the foot radius, through planar IK (``srl_lower_ik``); points out of reach are
        pulled in along the line from q2 to 99.5 % of the reach. Fourier-fitted in phase."""
        ee = self.structure.end_effectors[self.structure.mode("lower").end_effector]
        self.foot_radius = float(ee.contact_offset)
        chain = srl_chain(self.design, self.structure, self.human, "lower")
        j2 = chain.point[0, 0]
        l = self.design.to_vector()[:4]
        reach = 0.995 * (l[1] + l[2] + l[3])
        mount = self.structure.mount_position(self.human)
        p = np.arange(n) / n
        sole_x = self.ref.sole(p)[:, 0]
        q_leg = self.ref.q(p)
        floor = -self.ref.pelvis_z(p)  # the belt, relative to the hip joints
        low = np.maximum(self.leg.lowest(q_leg), floor)
        press = np.where(self.ref.in_stance(p), REPLAY_PRESS, 0.0)  # the kinematic stance of the reference
        q = np.zeros((n, 2))
        path = np.zeros((n, 2))
        prev = None
        for i in range(n):
            tgt = np.array([sole_x[i], mount[1], low[i] + self.foot_radius - press[i]])
            d = tgt - j2
            if np.linalg.norm(d[[0, 2]]) > reach:
                d[[0, 2]] *= reach / np.linalg.norm(d[[0, 2]])
                tgt = j2 + d
            qi = srl_lower_ik(self.design, self.structure, self.human, tgt, branch=-1)[0]
            if not np.isfinite(qi).all():
                qi = srl_lower_ik(self.design, self.structure, self.human, tgt, branch=1)[0]
            if not np.isfinite(qi).all():
                if prev is None:
                    raise ValueError(f"{self.env_id}: design {self.design} cannot reach the gait path")
                qi = prev
            q[i], path[i], prev = qi, tgt[[0, 2]], qi
        self.replay = tuple(FourierSeries.fit(p, q[:, j], REPLAY_HARMONICS) for j in range(2))
        self.replay_path = tuple(FourierSeries.fit(p, path[:, j], REPLAY_HARMONICS) for j in range(2))
        self._path_coef = np.stack([f.coef for f in self.replay_path], 1)
        self._replay_p = np.arange(360) / 360
        self._replay_grid = np.stack([f(self._replay_p) for f in self.replay], 1)
        self._replay_half_sq = 0.5 * (self._replay_grid**2).sum(1)  # nearest point by one product (`srl_phase`)

    def replay_q(self, p: float) -> tuple[np.ndarray, np.ndarray]:
        """SRL (q2, q3) and their time derivatives on the replay trajectory at phase ``p``."""
        (q0, d0, _), (q1, d1, _) = (f.value_and_derivatives(p) for f in self.replay)
        return np.array([q0, q1]), np.array([d0, d1]) / self.ref.stride_time

    def replay_foot(self, p: float) -> np.ndarray:
        """The SRL foot's replay path point (x, z) relative to the hip [m] at phase ``p``."""
        return stacked_values(self._path_coef, self.replay_path[0].k, p)

    # ---------------------------------------------------------------------------- state
    def clock_phase(self, side: str = "right") -> float:
        """Reference (clock) gait phase of a leg; the left leg is half a cycle after the right."""
        return float(np.mod(self._p0 + self.k * self.dt / self.ref.stride_time + (0.5 if side == "left" else 0.0),
                            1.0))

    def _phase_index(self) -> int:
        """The phase estimator's grid index of this step (one estimate per step: observation, reward and agents
        share it)."""
        if self._phase_cache[0] != self.k:
            d, (qs, vs) = self.physics.data, self._follow_hip_knee
            self._phase_cache = (self.k, self.phase_estimator.index(d.qpos[qs], d.qvel[vs]))
        return self._phase_cache[1]

    def estimated_phase(self) -> float:
        """The followed leg's phase from its hip angle's phase portrait (what an SRL's sensors could give)."""
        return self._phase_table[0][self._phase_index()]

    def target_phase(self) -> float:
        """The estimated phase plus the gait's offset, wrapped to [0, 1)."""
        return self._phase_table[1][self._phase_index()]

    def _build_phase_tables(self) -> None:
        """What the steps read at the estimated phase, per grid point of the estimator, each computed by the same
        scalar expression a step used to evaluate (identical values): the phase, the target phase, sin / cos of the
        phase (observation), and with the SRL the replay foot (x, z) and the reference stance at the target."""
        ph = [float(x) for x in self.phase_estimator.p]
        tp = [float(np.mod(x + self.offset, 1.0)) for x in ph]
        sc = [(float(np.sin(2 * np.pi * x)), float(np.cos(2 * np.pi * x))) for x in ph]
        foot = [self.replay_foot(x) for x in tp] if self.with_srl else None
        stance = [bool(self.ref.in_stance(x)) for x in tp]
        self._phase_table = (ph, tp, sc, foot, stance)

    def srl_phase(self) -> float:
        """The SRL's own phase: the nearest point of its replay trajectory in (q2, q3) (NaN without the SRL)."""
        if not self.with_srl:
            return float("nan")
        q = self.physics.srl.q
        return float(self._replay_p[nearest_grid_index(self._replay_grid, self._replay_half_sq, q, q[:0],
                                                       self._replay_w)])

    # ---------------------------------------------------------------------------- the scripted human
    def _human_torque(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """Leg torques of the scripted human (right hip, knee, ankle, left ...), before the strength limits:
        computed-torque PD tracking tau = M (qdd_ref + w^2 e + 2 w de) + bias, plus the stance legs' body-weight
        support -J^T (0, 0, F_i): F = m (g + zdd_ref + w_z^2 e_z + 2 w_z de_z) - (what the SRL foot carries),
        shared by the legs in contact in proportion to their phase's load share (`stance_load`); each leg's push
        acts at its support point, which rolls from the heel to the forefoot over stance (heel, ankle, forefoot
        rockers), along the line to the hip (as a leg's ground reaction does, roughly; the harness takes the
        horizontal). One compiled call (`srl_gym.envs.human_kernels.gait_human_torque`). ``lag_s`` tracks the
        reference that many seconds late and ``ref_offset`` (6,) [rad] shifts its angles (the delayed and noisy
        scripted humans of `srl_gym.multiagent.humans`)."""
        p = self.physics
        d, ix = p.data, p.ix
        if lag_s == 0.0:
            pr, pl, q_ref, qd_ref, qdd_ref, pelvis = self.reference_now()
        else:
            shift = lag_s / self.ref.stride_time
            pr, pl = self.clock_phase("right") - shift, self.clock_phase("left") - shift
            q_ref, qd_ref, qdd_ref = (x.ravel() for x in self.ref.state(np.array([pr, pl])))
            pelvis = tuple(float(x) for x in self.ref.pelvis_state(pr))
        if ref_offset is not None:
            q_ref = q_ref + ref_offset
        c = self._contact_state
        tau = np.empty(6)
        gait_human_torque(p.inertia(), p.human_v0, p.human_q0, d.qpos, d.qvel, d.qfrc_bias,
                          d.qfrc_passive, q_ref, qd_ref, qdd_ref, self._support_prm, ix["tz"], ix["vz"], pelvis,
                          c["srl"], (pr, pl), c["force"], d.site_xpos[ix["hip"]], d.xpos, d.xmat, d.xanchor,
                          d.xaxis, p.foot_bodies, p.leg_joints, tau)
        return tau

    #: steps of the episode's reference tabulated at a time (`reference_now`)
    REFERENCE_BLOCK = 512

    def reference_now(self) -> tuple:
        """The scripted human's reference at this step (no lag): (right phase, left phase, q_ref, qd_ref, qdd_ref
        (6,) [rad, rad/s, rad/s^2] in the legs' joint order, pelvis (z, zd, zdd) [m, m/s, m/s^2]), i.e. ``ref.state``
        at ``clock_phase``, read from a table of the episode's clock phases that is extended ``REFERENCE_BLOCK``
        steps at a time (the clock phase advances by dt / stride time per step); its arrays are read-only views of
        the table."""
        k = self.k
        tab = self._ref_table
        if tab is None or k >= tab[0] + len(tab[1]):
            ks = np.arange(k, k + self.REFERENCE_BLOCK)
            base = self._p0 + ks * self.dt / self.ref.stride_time
            pr, pl = np.mod(base, 1.0), np.mod(base + 0.5, 1.0)
            q, qd, qdd = self.ref.state(np.stack([pr, pl], 1).ravel())  # (2 n, 3), right then left per step
            for x in (q, qd, qdd):  # the rows handed out (`reference_now`) are views: read-only
                x.flags.writeable = False
            T = self.ref.stride_time
            pel = self.ref.pelvis
            z, zd, zdd = pel(pr), pel(pr, 1) / T, pel(pr, 2) / T**2
            tab = self._ref_table = (k, [(float(pr[i]), float(pl[i]), q[2 * i:2 * i + 2].ravel(),
                                          qd[2 * i:2 * i + 2].ravel(), qdd[2 * i:2 * i + 2].ravel(),
                                          (float(z[i]), float(zd[i]), float(zdd[i]))) for i in range(len(ks))])
        return tab[1][k - tab[0]]

    def human_tracking_torque(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """The built-in human's six leg torques at the current state, clipped to its strength (for scripted humans
        that drive ``step(..., human_torque=...)``)."""
        return clip(self._human_torque(lag_s, ref_offset), self._limits[:, 0], self._limits[:, 1])

    # ---------------------------------------------------------------------------- gym API
    def _reset_task(self, options: dict) -> dict:
        p = self.physics
        m, d = p.model, p.data
        mujoco.mj_resetData(m, d)
        p0 = options.get("phase")
        if p0 is not None and not (isinstance(p0, (int, float)) and np.isfinite(p0) and 0.0 <= p0 < 1.0):
            raise ValueError(f"{self.env_id}: options['phase'] must be in [0, 1), got {p0!r}")
        self._p0 = float(self.np_random.uniform(0.0, 1.0) if p0 is None else p0)
        self.k = 0
        self._ref_table = None
        self._phase_cache = (-1, 0)
        ix = p.ix
        pr, pl = self.clock_phase("right"), self.clock_phase("left")
        noise = self.np_random.normal(0.0, np.deg2rad(0.5), 6)
        d.qpos[p.human.qadr] = np.concatenate([self.ref.q(pr), self.ref.q(pl)]) + noise
        d.qvel[p.human.vadr] = np.concatenate([self.ref.qd(pr), self.ref.qd(pl)])
        d.qpos[ix["tz"]] = self.ref.pelvis_z(pr) + 0.003
        d.qvel[ix["vz"]] = self.ref.pelvis_z(pr, 1)
        d.qvel[ix["vx"]] = self.ref.speed
        d.ctrl[ix["tread"]] = self.ref.speed
        if self.with_srl:
            ps = np.mod((pl if self.follow == "left" else pr) + self.offset, 1.0)
            q, qd = self.replay_q(ps)
            d.qpos[p.srl.qadr], d.qvel[p.srl.vadr] = q, qd
        mujoco.mj_forward(m, d)
        if self.actuation is not None:
            self.actuation.reset()
        self._grf_peak = [0.0, 0.0]  # each foot's peak low-passed vertical GRF so far [N] (right, left)
        self._grf_f = [0.0, 0.0]
        self._cop = CoPStats()
        self._overlap_n = self._overlap_hits = 0
        self.fallen = False
        self._contact_state = p.contacts()
        return {"phase": self._p0, "stride_time": self.ref.stride_time, "speed": self.ref.speed}

    def _get_obs(self) -> np.ndarray:
        p = self.physics
        d, ix, h = p.data, p.ix, p.human
        o = self._obs_buf  # filled in place (the SRL's entries stay zero without the SRL), returned as a copy
        o[0:6] = d.qpos[h.qsl]
        o[6:12] = d.qvel[h.vsl]
        o[12], o[13] = d.qpos[ix["tz"]], d.qvel[ix["vz"]]
        hip = d.site_xpos[ix["hip"]]
        if self.with_srl:
            o[14:16] = d.qpos[p.srl.qsl]
            o[16:18] = d.qvel[p.srl.vsl]
            foot = d.site_xpos[ix["ssite"]]
            o[20], o[21] = foot[0] - hip[0], foot[2] - hip[2]
            o[24] = float(self._contact_state["srl"] > CONTACT_BW * self.body_weight)
        o[18], o[19] = self._phase_table[2][self._phase_index()]
        fq = d.qpos[h.qadr[self._follow_cols]]
        o[22:24] = self.leg.ankle(fq[0], fq[1]) + self._sole_below_ankle
        return o.copy()

    def srl_foot_relative(self) -> np.ndarray:
        """SRL foot (x, z) relative to the hip joint [m]."""
        return self.physics.data.site_xpos[self.physics.ix["ssite"]][[0, 2]] - self.physics.hip_xz()

    def _control(self, a: np.ndarray, human_torque: np.ndarray | None = None) -> None:
        """``human_torque`` (six leg torques [N m], right hip, knee, ankle, then left) replaces the built-in human for
        this step, clipped to its strength as the built-in one is (the human agent of `srl_gym.multiagent` drives the
        same env this way)."""
        p = self.physics
        d, ix = p.data, p.ix
        if human_torque is None:
            tau = self.human_tracking_torque()
        else:
            tau = np.asarray(human_torque, float)
            if tau.shape != (6,) or not np.isfinite(tau).all():
                raise ValueError(f"{self.env_id}: human_torque must be 6 finite leg torques, got {tau.tolist()}")
            tau = clip(tau, self._limits[:, 0], self._limits[:, 1])
        self._tau = tau
        d.ctrl[p.human.act] = tau
        d.ctrl[ix["tread"]] = self.ref.speed
        if self.with_srl:
            self.actuation.apply(a)

    def _after_step(self) -> None:
        p = self.physics
        self.k += 1
        c = self._contact_state = p.contacts()
        f0, f1 = c["force"].tolist()
        total = f0 + f1
        # peaks of the 50 ms low-passed force (a force plate's filtered signal; contact impulses do not count)
        a_f = self._dt / (GRF_FILTER_S + self._dt)
        g, peak = self._grf_f, self._grf_peak
        g[0] += a_f * (f0 - g[0])
        g[1] += a_f * (f1 - g[1])
        peak[0], peak[1] = max(peak[0], g[0]), max(peak[1], g[1])
        self._cop_now = None
        if total > COP_MIN_BW * self.human_weight:
            (m0x, m0y), (m1x, m1y) = c["moment"].tolist()  # each foot's force x CoP
            self._cop_now = ((m0x + m1x) / total - float(p.data.site_xpos[p.ix["hip"], 0]), (m0y + m1y) / total)
            if self.k * self._dt >= COP_SKIP_S:
                self._cop.add(*self._cop_now)
        self.fallen = bool(p.data.qpos[p.ix["tz"]] < self._fall_z)

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        c = self._contact_state
        act = self._act
        i = self._phase_index()
        ph_tab, tp_tab, _, foot_tab, stance_tab = self._phase_table
        ph, tp = ph_tab[i], tp_tab[i]
        follow_contact = bool(c["force"][self._follow_index] > CONTACT_BW * self.human_weight)
        s = {"phase": ph, "target_phase": tp, "follow_contact": follow_contact}
        if self.with_srl:
            srl_contact = bool(c["srl"] > CONTACT_BW * self.body_weight)
            target_stance = follow_contact if self.offset == 0.0 else stance_tab[i]
            self._overlap_n += 1
            self._overlap_hits += int(srl_contact == target_stance)
            site = self.physics.data.site_xpos
            foot, hip, r = site[self._srl_site], site[self._hip_site], foot_tab[i]
            e = self._track_buf  # (SRL foot - hip) - replay point, (x, z): srl_foot_relative() - replay_foot(tp)
            e[0], e[1] = (foot[0] - hip[0]) - r[0], (foot[2] - hip[2]) - r[1]
            track_err = norm(e)
            phase_err = (self.srl_phase() - tp + 0.5) % 1.0 - 0.5  # wrap_phase (Python's float % is np.mod's)
            overlap = self._overlap_hits / self._overlap_n
            terms = {"reward_track": -self.w["track"] * track_err / self.track_scale,
                     "reward_phase": self.w["phase"] * float(np.cos(2 * np.pi * phase_err)),
                     "reward_contact": self.w["contact"] * float(srl_contact == target_stance),
                     "reward_support": self.w["support"] * float(target_stance)
                     * min(c["srl"] / (self.support_bw * self.body_weight), 1.0)}
            success = (not self.fallen) and overlap >= self.SUCCESS_OVERLAP
        else:
            srl_contact, target_stance, track_err, phase_err, overlap = False, False, None, None, None
            terms = {}
            success = not self.fallen
        s.update(srl_contact=srl_contact, target_stance=target_stance, track_error=track_err, phase_error=phase_err,
                 stance_overlap=overlap, is_success=bool(success))
        self._step_state = s
        terms["reward_emg"] = -self.w["emg"] * float(act.sum()) / len(act)
        return sum_terms(terms), terms

    def _effort_torque(self) -> np.ndarray:
        return self._tau

    def _effort_posture(self) -> tuple[np.ndarray, np.ndarray]:
        h = self.physics.human
        return h.q, h.qd

    def _get_info(self) -> dict:
        c, s = self._contact_state, self._step_state
        return {"grf": {"right": float(c["force"][0]), "left": float(c["force"][1])},
                "grf_peak": {"right": self._grf_peak[0], "left": self._grf_peak[1]},
                "srl_grf": float(c["srl"]), "cop": self._cop_now,
                "cop_metrics": self._cop.sway() if self._cop.n >= 3 else None,
                "phase": s["phase"], "target_phase": s["target_phase"], "phase_error": s["phase_error"],
                "track_error": s["track_error"], "srl_contact": s["srl_contact"], "target_stance": s["target_stance"],
                "follow_contact": s["follow_contact"], "stance_overlap": s["stance_overlap"], "fallen": self.fallen,
                "is_success": s["is_success"], "tau_h": self._tau.copy(),
                "tau_r": self.physics.srl.torque if self.with_srl else np.zeros(2)}

    def unassisted_state(self) -> np.ndarray:
        return self.physics.unassisted_state(self._contact_state)

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """The six leg torques the same human needs without the SRL (`GaitPhysics.unassisted_torque`), within its
        strength [N m]."""
        tau = self.physics.unassisted_torque(self._contact_state if state is None else None, state)
        return clip(tau, self._limits[:, 0], self._limits[:, 1])

    def _terminated(self) -> bool:
        return self.fallen

    def step(self, action, human_torque: np.ndarray | None = None):
        """Gymnasium step; ``human_torque`` as in ``_control``."""
        return super().step(action, human_torque=human_torque)

    def episode_metrics(self, infos: list[dict]) -> dict:
        out = super().episode_metrics(infos)
        last = infos[-1] if infos else {}
        for k in ("grf_peak", "cop_metrics", "stance_overlap"):
            if last.get(k) is not None:
                out[k] = last[k]
        return out
