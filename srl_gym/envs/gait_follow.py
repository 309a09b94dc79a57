"""``srl_gym/GaitFollow-v0``: the lower-limb SRL walks beside a human on a treadmill, following one leg."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from srl_gym.design import SRLDesign
from srl_gym.emg import EMGProxy
from srl_gym.envs.base import (
    DIVERGENCE_REWARD,
    OffscreenRenderMixin,
    check_env_options,
    checked_action,
    physics_diverged,
    sum_terms,
)
from srl_gym.human import SIDE_SUFFIX, SIDES, make_human
from srl_gym.human_motion import FourierSeries, GaitLeg, gait_reference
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
        self.s = np.zeros(2)
        self.ss = np.zeros(3)  # sum ap^2, ml^2, ap ml

    def add(self, ap: float, ml: float) -> None:
        self.n += 1
        self.s += (ap, ml)
        self.ss += (ap * ap, ml * ml, ap * ml)

    def sway(self) -> dict[str, float]:
        """The same numbers as ``cop_sway`` of the samples added (population SDs, sample covariance)."""
        n, (ma, mm) = self.n, self.s / self.n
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
    return np.clip(np.minimum((p - on) / LOAD_RAMP, (off - p) / LOAD_RAMP), 0.0, 1.0)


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

    def __call__(self, angles: np.ndarray, velocities: np.ndarray) -> float:
        x = np.concatenate([angles, np.asarray(velocities) / self.scale]) / self.std
        return float(self.p[np.argmin(((self.grid - x) ** 2).sum(1))])


def wrap_phase(d) -> np.ndarray:
    """Phase difference wrapped to [-0.5, 0.5)."""
    return np.mod(np.asarray(d, float) + 0.5, 1.0) - 0.5


class GaitFollowEnv(OffscreenRenderMixin, gym.Env):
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
    ``action`` = q2, q3 torques as fractions of the motors' peak torques.

    ## Observation (float64, 25)
    human leg angles (hip, knee, ankle; right then left) and velocities; pelvis height and vertical velocity;
    SRL q2, q3 and velocities; sin/cos of the followed leg's estimated gait phase (phase portrait of its hip);
    SRL foot (x, z) and the followed leg's sole point (x, z) relative to the hip joint [m]; SRL foot contact.

    ## Reward
    ``reward_track`` = -w x |SRL foot - its replay path at the followed leg's estimated phase (+ offset)| / 0.1 m;
    ``reward_phase`` = w cos(2 pi phase error); ``reward_contact`` = w when the SRL foot is in contact exactly in
    the target's stance; ``reward_support`` = w min(SRL vertical GRF / 0.2 body weight, 1) in stance;
    ``reward_emg`` = -w x mean EMG proxy of soleus and medial gastrocnemius (both legs).

    ## Episode end
    Truncation at the registered limit (1000 steps = 10 s, about 7 strides); termination on a fall or if the
    physics diverges. ``info``: reward terms, ``emg``/``emg_unassisted`` per muscle and leg, ``grf`` (each
    human foot's vertical GRF [N]) and ``grf_peak`` (of the 50 ms low-passed force), ``srl_grf``, ``cop``
    (x: AP relative to the hip, y: ML) and
    ``cop_metrics`` of the episode so far (95 % ellipse area, ML and AP deviation; None before the first
    samples), ``phase`` (followed leg,
    estimated), ``phase_error``, ``stance_overlap`` (fraction of steps whose SRL contact matches the followed
    foot's contact, shifted by the offset), ``fallen``, ``is_success`` (not fallen and overlap >= 0.8; without
    the SRL: not fallen), ``tau_h`` (six leg torques), ``tau_r``.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/GaitFollow-v0"
    TAU_H_LABELS = tuple(f"{j.split('_')[0]} {s}" for s in ("right", "left") for j in LEG_DOFS)
    NO_DEVICE_KWARGS = {"with_srl": False}
    SUCCESS_OVERLAP = 0.8

    def __init__(self, design: SRLDesign | str | np.ndarray | list | None = None, human: str | None = None,
                 strength: float | None = None, follow: str | None = None, gait: str = "two_point",
                 speed_kmh: float | None = None, stride_time: float | None = None, track_weight: float = 1.0,
                 phase_weight: float = 0.5, contact_weight: float = 0.5, support_weight: float = 0.5,
                 emg_weight: float = 1.0, human_bandwidth_hz: float = 3.0, frame_skip: int = 5,
                 render_mode: str | None = None, width: int = 480, height: int = 360, robot: str = "srl_huo2025",
                 with_srl: bool = True):
        check_env_options(self, render_mode, frame_skip, strength)
        if gait not in GAITS:
            raise ValueError(f"{self.env_id}: gait must be one of {list(GAITS)}, got {gait!r}")
        if follow is not None and follow not in SIDES:
            raise ValueError(f"{self.env_id}: follow must be one of {list(SIDES)} or None, got {follow!r}")
        self.design = SRLDesign.coerce(design)
        overrides = {} if strength is None else {"strength_impaired": float(strength)}
        self.human = make_human(human, **overrides)
        self.structure = SRLStructure.load(robot)
        self.with_srl = bool(with_srl)
        mount = self.human.config.impaired_side
        self.follow = follow or ("left" if mount == "right" else "right")
        self.gait, self.offset = gait, GAITS[gait]
        self.frame_skip = int(frame_skip)
        self.w = {"track": track_weight, "phase": phase_weight, "contact": contact_weight, "support": support_weight,
                  "emg": emg_weight}
        self.render_mode, self.width, self.height = render_mode, width, height
        self._renderer = None
        self.leg = GaitLeg.of(self.human)
        self.ref = gait_reference(self.leg, speed_kmh=speed_kmh, stride_time=stride_time)
        self.model = build_gait_scene(self.human, self.design if self.with_srl else None, self.structure)
        self.data = mujoco.MjData(self.model)
        self.ref_model = build_gait_scene(self.human, None, self.structure)
        self.ref_data = mujoco.MjData(self.ref_model)
        self._idx = self._indices(self.model, self.with_srl)
        self._ridx = self._indices(self.ref_model, False)
        self._limits = np.array([[-self.human.joints[n.split("/")[1]].torque_limits[0],
                                  self.human.joints[n.split("/")[1]].torque_limits[1]] for n in HUMAN_JOINTS])
        self.emg = EMGProxy(self.human)
        self._emg_ref = EMGProxy(self.human)
        self._emg_idx = np.array([self.emg.joint_names.index(n.split("/")[1]) for n in HUMAN_JOINTS])
        self._muscle_names = tuple(mu + SIDE_SUFFIX[s] for mu in MUSCLES for s in SIDES)
        self._muscles = np.array([self.emg.index(n) for n in self._muscle_names])
        self.w_h = 2 * np.pi * float(human_bandwidth_hz)
        self.w_z = 2 * np.pi * 2.0
        self._mass, self._ref_mass = float(sum(self.model.body_mass)), float(sum(self.ref_model.body_mass))
        self.body_weight = self._mass * 9.81
        self.human_weight = self._ref_mass * 9.81
        self._fall_z = float(self.ref.pelvis_z(np.linspace(0, 1, 200)).min()) - FALL_DROP
        fi = SIDES.index(self.follow)
        self._follow_cols = np.arange(3 * fi, 3 * fi + 3)
        self.phase_estimator = PhaseEstimator(self.ref.joints[0], self.ref.joints[1], self.ref.stride_time)
        if self.with_srl:
            self._build_replay()
        self._fullM = np.zeros((self.model.nv, self.model.nv))
        self._fullM_ref = np.zeros((self.ref_model.nv, self.ref_model.nv))
        self._jac = np.zeros((3, self.model.nv))
        self._jac_ref = np.zeros((3, self.ref_model.nv))
        self._f6 = np.zeros(6)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(25,), dtype=np.float64)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

    # ---------------------------------------------------------------------------- model bookkeeping
    @staticmethod
    def _indices(m, with_srl: bool) -> dict:
        ix = {"q": np.array([m.joint(n).qposadr[0] for n in HUMAN_JOINTS]),
              "v": np.array([m.joint(n).dofadr[0] for n in HUMAN_JOINTS]),
              "a": np.array([m.actuator(n + "_motor").id for n in HUMAN_JOINTS]),
              "tx": m.joint("human/tx").qposadr[0], "tz": m.joint("human/tz").qposadr[0],
              "vx": m.joint("human/tx").dofadr[0], "vz": m.joint("human/tz").dofadr[0],
              "tread": m.actuator("human/treadmill").id, "hip": m.site("human/hip").id,
              "feet": [m.geom(f"human/foot{SIDE_SUFFIX[s]}_geom").id for s in SIDES],
              "foot_bodies": [m.body(f"human/foot{SIDE_SUFFIX[s]}").id for s in SIDES],
              "floor": m.geom("floor").id}
        if with_srl:
            ix.update(sq=np.array([m.joint(n).qposadr[0] for n in SRL_JOINTS]),
                      sv=np.array([m.joint(n).dofadr[0] for n in SRL_JOINTS]),
                      sa=np.array([m.actuator(n + "_motor").id for n in SRL_JOINTS]),
                      sfoot=m.geom("srl/foot_geom").id, ssite=m.site("srl/foot").id)
        return ix

    @property
    def dt(self) -> float:
        return self.model.opt.timestep * self.frame_skip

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
        self._replay_p = np.arange(360) / 360
        self._replay_grid = np.stack([f(self._replay_p) for f in self.replay], 1)

    def replay_q(self, p: float) -> tuple[np.ndarray, np.ndarray]:
        """SRL (q2, q3) and their time derivatives on the replay trajectory at phase ``p``."""
        q = np.array([f(p) for f in self.replay])
        qd = np.array([f(p, 1) for f in self.replay]) / self.ref.stride_time
        return q, qd

    def replay_foot(self, p: float) -> np.ndarray:
        return np.array([f(p) for f in self.replay_path])

    # ---------------------------------------------------------------------------- state
    def clock_phase(self, side: str = "right") -> float:
        """Reference (clock) gait phase of a leg; the left leg is half a cycle after the right."""
        return float(np.mod(self._p0 + self.k * self.dt / self.ref.stride_time + (0.5 if side == "left" else 0.0),
                            1.0))

    def estimated_phase(self) -> float:
        """The followed leg's phase from its hip angle's phase portrait (what an SRL's sensors could give)."""
        if self._phase_cache[0] != self.k:  # one estimate per step (observation, reward and agents share it)
            c = self._follow_cols[:2]
            p = self.phase_estimator(self.data.qpos[self._idx["q"][c]], self.data.qvel[self._idx["v"][c]])
            self._phase_cache = (self.k, p)
        return self._phase_cache[1]

    def target_phase(self) -> float:
        return float(np.mod(self.estimated_phase() + self.offset, 1.0))

    def srl_phase(self) -> float:
        """The SRL's own phase: the nearest point of its replay trajectory in (q2, q3) (NaN without the SRL)."""
        if not self.with_srl:
            return float("nan")
        q = self.data.qpos[self._idx["sq"]]
        grid = self._replay_grid
        return float(self._replay_p[np.argmin(((grid - q) ** 2).sum(1))])

    def _hip_xz(self, m, d, ix) -> np.ndarray:
        return d.site_xpos[ix["hip"]][[0, 2]]

    def _contacts(self, m, d, ix) -> dict:
        """Vertical contact force and centre of pressure of each human foot and of the SRL foot."""
        feet = {g: i for i, g in enumerate(ix["feet"])}
        force = np.zeros(2)
        moment = np.zeros((2, 2))
        srl = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            g = c.geom1 if c.geom2 == ix["floor"] else (c.geom2 if c.geom1 == ix["floor"] else -1)
            if g < 0:
                continue
            mujoco.mj_contactForce(m, d, i, self._f6)
            fz = abs(float(self._f6[0] * c.frame[2]))
            if g in feet:
                k = feet[g]
                force[k] += fz
                moment[k] += fz * c.pos[:2]
            elif ix.get("sfoot") == g:
                srl += fz
        cop = np.where(force[:, None] > 0, moment / np.maximum(force[:, None], 1e-12), np.nan)
        return {"force": force, "cop": cop, "srl": srl}

    # ---------------------------------------------------------------------------- the scripted human
    def _human_torque(self, m, d, ix, fullM, jac, contacts: dict, srl_force: float, mass: float,
                      lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """Leg torques of the scripted human (right hip, knee, ankle, left ...), before the strength limits:
        computed-torque PD tracking tau = M (qdd_ref + w^2 e + 2 w de) + bias, plus the stance legs' body-weight
        support -J^T (0, 0, F_i): F = m (g + zdd_ref + w_z^2 e_z + 2 w_z de_z) - (what the SRL foot carries),
        shared by the legs in contact in proportion to their phase's load share (`stance_load`). ``lag_s`` tracks
        the reference that many seconds late and ``ref_offset`` (6,) [rad] shifts its angles (the delayed and noisy
        scripted humans of `agents.human`)."""
        shift = lag_s / self.ref.stride_time
        pr, pl = self.clock_phase("right") - shift, self.clock_phase("left") - shift
        q_ref, qd_ref, qdd_ref = (x.ravel() for x in self.ref.state(np.array([pr, pl])))
        if ref_offset is not None:
            q_ref = q_ref + ref_offset
        v = ix["v"]
        e, ed = q_ref - d.qpos[ix["q"]], qd_ref - d.qvel[v]
        mujoco.mj_fullM(m, d, fullM)
        M = fullM[np.ix_(v, v)]
        tau = M @ (qdd_ref + self.w_h**2 * e + 2.0 * self.w_h * ed) + d.qfrc_bias[v] - d.qfrc_passive[v]
        z, zd = d.qpos[ix["tz"]], d.qvel[ix["vz"]]
        ez = self.ref.pelvis_z(pr) - z
        ezd = self.ref.pelvis_z(pr, 1) - zd
        F = mass * (9.81 + self.ref.pelvis_z(pr, 2) + self.w_z**2 * ez + 2.0 * self.w_z * ezd) - srl_force
        on_belt = contacts["force"] > CONTACT_BW * mass * 9.81
        share = stance_load([pr, pl], self.ref.contact_on, self.ref.contact_off) * on_belt
        if F > 0 and share.sum() > 0:
            share = share / share.sum()
            hip = d.site_xpos[ix["hip"]]
            for k, p in enumerate((pr, pl)):
                if share[k] == 0:
                    continue
                body = ix["foot_bodies"][k]
                # the support point rolls from the heel to the forefoot over stance (heel, ankle, forefoot rockers)
                on, off = self.ref.contact_on, self.ref.contact_off
                roll = float(np.clip((np.mod(p, 1.0) - on) / (off - on), 0.0, 1.0))
                local = np.array([-self.leg.heel + roll * ROLL_END * self.leg.foot, 0.0, -self.leg.ankle_height])
                point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ local
                # the push acts along the line from the support point to the hip (as a leg's ground reaction does,
                # roughly): vertical component F share, the horizontal one taken by the harness
                line = hip - point
                f = F * share[k] * np.array([line[0] / max(line[2], 0.2), 0.0, 1.0])
                mujoco.mj_jac(m, d, jac, None, point, body)
                cols = v[3 * k:3 * k + 3]
                tau[3 * k:3 * k + 3] -= jac[:, cols].T @ f
        return tau

    def human_tracking_torque(self, lag_s: float = 0.0, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """The built-in human's six leg torques at the current state, clipped to its strength (for scripted humans
        that drive ``step(..., human_torque=...)``)."""
        c = self._contact_state
        tau = self._human_torque(self.model, self.data, self._idx, self._fullM, self._jac, c, c["srl"],
                                 self._mass, lag_s, ref_offset)
        return np.clip(tau, self._limits[:, 0], self._limits[:, 1])

    def _activations(self, proxy: EMGProxy, tau: np.ndarray) -> np.ndarray:
        full = np.zeros(len(proxy.joint_names))
        full[self._emg_idx] = tau
        return proxy.activations(full)[self._muscles]

    # ---------------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        p0 = options.get("phase")
        if p0 is not None and not (np.isfinite(p0) and 0.0 <= p0 < 1.0):
            raise ValueError(f"{self.env_id}: options['phase'] must be in [0, 1), got {p0!r}")
        self._p0 = float(self.np_random.uniform(0.0, 1.0) if p0 is None else p0)
        self.k = 0
        self._phase_cache = (-1, 0.0)
        ix = self._idx
        pr, pl = self.clock_phase("right"), self.clock_phase("left")
        noise = self.np_random.normal(0.0, np.deg2rad(0.5), 6)
        d.qpos[ix["q"]] = np.concatenate([self.ref.q(pr), self.ref.q(pl)]) + noise
        d.qvel[ix["v"]] = np.concatenate([self.ref.qd(pr), self.ref.qd(pl)])
        d.qpos[ix["tz"]] = self.ref.pelvis_z(pr) + 0.003
        d.qvel[ix["vz"]] = self.ref.pelvis_z(pr, 1)
        d.qvel[ix["vx"]] = self.ref.speed
        d.ctrl[ix["tread"]] = self.ref.speed
        if self.with_srl:
            ps = np.mod((pl if self.follow == "left" else pr) + self.offset, 1.0)
            q, qd = self.replay_q(ps)
            d.qpos[ix["sq"]], d.qvel[ix["sv"]] = q, qd
        mujoco.mj_forward(m, d)
        self.grf_peak = np.zeros(2)
        self._grf_f = np.zeros(2)
        self._cop = CoPStats()
        self._overlap_n = self._overlap_hits = 0
        self.fallen = False
        self.emg._lam[:] = 0.0
        self._emg_ref._lam[:] = 0.0
        self._contact_state = self._contacts(m, d, ix)
        return self._obs(), {"phase": self._p0, "stride_time": self.ref.stride_time, "speed": self.ref.speed}

    def _obs(self) -> np.ndarray:
        d, ix = self.data, self._idx
        hip = self._hip_xz(self.model, d, ix)
        ph = self.estimated_phase()
        fq = d.qpos[ix["q"][self._follow_cols]]
        sole = self.leg.points(*fq)["ankle"] + np.array([0.0, -self.leg.ankle_height])
        if self.with_srl:
            srl = np.concatenate([d.qpos[ix["sq"]], d.qvel[ix["sv"]]])
            foot = d.site_xpos[ix["ssite"]][[0, 2]] - hip
            contact = float(self._contact_state["srl"] > CONTACT_BW * self.body_weight)
        else:
            srl, foot, contact = np.zeros(4), np.zeros(2), 0.0
        return np.concatenate([d.qpos[ix["q"]], d.qvel[ix["v"]], [d.qpos[ix["tz"]], d.qvel[ix["vz"]]], srl,
                               [np.sin(2 * np.pi * ph), np.cos(2 * np.pi * ph)], foot, sole, [contact]]
                              ).astype(np.float64)

    def step(self, action, human_torque: np.ndarray | None = None):
        """Gymnasium step. ``human_torque`` (six leg torques [N m], right hip, knee, ankle, then left) replaces the
        built-in human for this step, clipped to its strength as the built-in one is (the human agent of
        `srl_gym.multiagent` drives the same env this way); the unassisted reference stays the built-in human."""
        a = checked_action(self.env_id, self.action_space, action)
        m, d, ix = self.model, self.data, self._idx
        if human_torque is None:
            tau = self.human_tracking_torque()
        else:
            tau = np.asarray(human_torque, float)
            if tau.shape != (6,) or not np.isfinite(tau).all():
                raise ValueError(f"{self.env_id}: human_torque must be 6 finite leg torques, got {tau.tolist()}")
            tau = np.clip(tau, self._limits[:, 0], self._limits[:, 1])
        d.ctrl[ix["a"]] = tau
        d.ctrl[ix["tread"]] = self.ref.speed
        if self.with_srl:
            d.ctrl[ix["sa"]] = np.clip(a, -1, 1) * m.actuator_ctrlrange[ix["sa"], 1]
        # the same human without the SRL, at the same state: its torque is the unassisted reference
        rm, rd, rx = self.ref_model, self.ref_data, self._ridx
        rd.qpos[rx["q"]], rd.qvel[rx["v"]] = d.qpos[ix["q"]], d.qvel[ix["v"]]
        rd.qpos[[rx["tx"], rx["tz"]]] = d.qpos[[ix["tx"], ix["tz"]]]
        rd.qvel[[rx["vx"], rx["vz"]]] = d.qvel[[ix["vx"], ix["vz"]]]
        mujoco.mj_forward(rm, rd)
        tau_u = self._human_torque(rm, rd, rx, self._fullM_ref, self._jac_ref, self._contacts(rm, rd, rx), 0.0,
                                   self._ref_mass)
        tau_u = np.clip(tau_u, self._limits[:, 0], self._limits[:, 1])
        mujoco.mj_step(m, d, nstep=self.frame_skip)
        self.k += 1
        if physics_diverged(d):
            return (np.nan_to_num(self._obs()), float(DIVERGENCE_REWARD), True, False,
                    {"physics_diverged": True, "reward_diverged": DIVERGENCE_REWARD})
        c = self._contact_state = self._contacts(m, d, ix)
        act = self._activations(self.emg, tau)
        act_u = self._activations(self._emg_ref, tau_u)
        hip = self._hip_xz(m, d, ix)
        total = float(c["force"].sum())
        # peaks of the 50 ms low-passed force (a force plate's filtered signal; contact impulses do not count)
        a_f = self.dt / (GRF_FILTER_S + self.dt)
        self._grf_f = self._grf_f + a_f * (c["force"] - self._grf_f)
        self.grf_peak = np.maximum(self.grf_peak, self._grf_f)
        cop = None
        if total > COP_MIN_BW * self.human_weight:
            cop_xy = np.nansum(c["cop"] * c["force"][:, None], axis=0) / total
            cop = (float(cop_xy[0] - hip[0]), float(cop_xy[1]))
            if self.k * self.dt >= COP_SKIP_S:
                self._cop.add(cop[0], cop[1])
        self.fallen = bool(d.qpos[ix["tz"]] < self._fall_z)
        ph = self.estimated_phase()
        tp = float(np.mod(ph + self.offset, 1.0))
        fi = SIDES.index(self.follow)
        follow_contact = bool(c["force"][fi] > CONTACT_BW * self.human_weight)
        if self.with_srl:
            srl_contact = bool(c["srl"] > CONTACT_BW * self.body_weight)
            target_stance = follow_contact if self.offset == 0.0 else bool(self.ref.in_stance(tp))
            self._overlap_n += 1
            self._overlap_hits += int(srl_contact == target_stance)
            foot = d.site_xpos[ix["ssite"]][[0, 2]] - hip
            track_err = float(np.linalg.norm(foot - self.replay_foot(tp)))
            phase_err = float(wrap_phase(self.srl_phase() - tp))
            overlap = self._overlap_hits / self._overlap_n
            terms = {"reward_track": -self.w["track"] * track_err / 0.1,
                     "reward_phase": self.w["phase"] * float(np.cos(2 * np.pi * phase_err)),
                     "reward_contact": self.w["contact"] * float(srl_contact == target_stance),
                     "reward_support": self.w["support"] * float(target_stance)
                     * min(c["srl"] / (0.2 * self.body_weight), 1.0)}
            success = (not self.fallen) and overlap >= self.SUCCESS_OVERLAP
            tau_r = d.actuator_force[ix["sa"]].copy()
        else:
            srl_contact, target_stance, track_err, phase_err, overlap = False, False, None, None, None
            terms = {}
            success = not self.fallen
            tau_r = np.zeros(2)
        terms["reward_emg"] = -self.w["emg"] * float(act.mean())
        reward = sum_terms(terms)
        names = self._muscle_names
        info = {**terms, "physics_diverged": False, "emg": dict(zip(names, map(float, act))),
                "emg_unassisted": dict(zip(names, map(float, act_u))),
                "grf": {"right": float(c["force"][0]), "left": float(c["force"][1])},
                "grf_peak": {"right": float(self.grf_peak[0]), "left": float(self.grf_peak[1])},
                "srl_grf": float(c["srl"]), "cop": cop,
                "cop_metrics": self._cop.sway() if self._cop.n >= 3 else None,
                "phase": ph, "target_phase": tp, "phase_error": phase_err, "track_error": track_err,
                "srl_contact": srl_contact, "target_stance": target_stance, "follow_contact": follow_contact,
                "stance_overlap": overlap, "fallen": self.fallen, "is_success": bool(success),
                "tau_h": tau.copy(), "tau_r": tau_r}
        return self._obs(), float(reward), self.fallen, False, info
