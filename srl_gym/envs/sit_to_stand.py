"""``srl_gym/SitToStand-v0``: the lower-limb SRL braces on the floor and supports a human rising from a chair."""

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
from srl_gym.human_motion import seated_on, split_sides, sts_motion, sts_reference
from srl_gym.kinematics import srl_lower_ik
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


class SitToStandEnv(OffscreenRenderMixin, gym.Env):
    """Sit-to-stand (Huo §IV-C-4/§IV-D) with the SRL in lower-limb mode braced on the floor.

    Sagittal model (`srl_gym.models.sts`): the human is Huo's triple inverted pendulum (shin, thigh, HAT;
    feet on the floor) on a chair of ``chair_height``; the SRL (design l1..l4, Table II motors) hangs from
    its waist pivot. The human is torque-driven: computed-torque PD tracking of the four-stage STS reference
    (`srl_gym.human_motion`; ``duration`` s), the lumped joint torque shared equally by the legs and each
    leg clipped to its MVC x strength (``strength`` = the impaired side's factor), so a weak human really
    cannot rise. Before seat-off the chair carries the thighs (``_human_torque``).

    The first step *selects the contact* (bracing contact selection): ``action[0]`` in [-1, 1] sets the
    horizontal offset c of the SRL foot from the human's feet in ``contact_range`` (default [-0.5, 0.5] m);
    the leg is placed there by inverse kinematics and its foot pinned to the floor (a base plate; a weld
    would lock the chain, see `srl_gym.models.sts`). An unreachable c leaves the SRL unbraced. Every later
    step, ``action[1:3]`` are the q2, q3 torques as fractions of the motors' peak torques.

    ## Observation (float64, 19)
    human joint angles (ankle dorsiflexion, knee flexion, hip flexion) and velocities; their reference;
    SRL q2, q3 and velocities; braced flag; chosen c; time since start / duration; hip (x, z) and the
    whole-body CoM x relative to the feet [m].

    ## Reward
    ``reward_emg`` = -w_emg x mean EMG proxy of vastus lateralis (both legs); ``reward_power`` = -w_power x
    sum |tau_SRL qdot_SRL| / 100 W; ``reward_success`` = +w_success while standing (knee < 15 deg, hip < 20 deg
    flexion, CoM over the feet, after the reference has reached full stance).

    ## Episode end
    Truncation at the registered limit (350 steps = 3.5 s); termination if the physics diverges. ``info``:
    reward terms, ``emg``/``emg_unassisted`` (vastus lateralis, rectus femoris, gluteus maximus per leg),
    ``grf`` (vertical ground reaction of the feet, per leg [N]; the sagittal model halves the total), ``grf_peak``
    per leg so far (of the 50 ms low-passed force), ``contact_c``,
    ``braced``, ``standing``, ``is_success`` (standing at this step), ``tau_h`` (lumped human torques).
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/SitToStand-v0"
    TAU_H_LABELS = ("ankle dorsiflexion", "knee flexion", "hip flexion")  # info["tau_h"], both legs [N m]
    NO_DEVICE_KWARGS = {"with_srl": False}  # the comparison of `srl_gym.evaluate`: the same human without the SRL

    def __init__(self, design: SRLDesign | str | np.ndarray | list | None = None, human: str | None = None,
                 strength: float | None = None, chair_height: float = 0.43, duration: float = 2.5,
                 contact_range: tuple[float, float] = (-0.5, 0.5), emg_weight: float = 1.0, power_weight: float = 0.1,
                 success_weight: float = 1.0, human_bandwidth_hz: float = 3.0, frame_skip: int = 5,
                 render_mode: str | None = None, width: int = 480, height: int = 360, robot: str = "srl_huo2025",
                 with_srl: bool = True):
        check_env_options(self, render_mode, frame_skip, strength)
        if not (0.5 <= duration <= 10.0):
            raise ValueError(f"{self.env_id}: duration must be in [0.5, 10] s, got {duration!r}")
        lo, hi = contact_range
        if not (-1.0 <= lo < hi <= 1.0):
            raise ValueError(f"{self.env_id}: contact_range must satisfy -1 <= low < high <= 1 m, "
                             f"got {contact_range!r}")
        self.design = SRLDesign.coerce(design)
        overrides = {} if strength is None else {"strength_impaired": float(strength)}
        self.human = make_human(human, **overrides)
        self.structure = SRLStructure.load(robot)
        self.pend = sts_pendulum(self.human, self.structure)
        self.chair_height, self.contact_range = float(chair_height), (float(lo), float(hi))
        self.frame_skip = int(frame_skip)
        self.w = {"emg": emg_weight, "power": power_weight, "success": success_weight}
        self.render_mode, self.width, self.height = render_mode, width, height
        self._renderer = None
        self.with_srl = bool(with_srl)
        self.motion = seated_on(sts_motion(), self.pend, self.chair_height, THIGH_RADIUS)
        sh, kn, ln = (a[0] for a in (self.motion.shank, self.motion.knee, self.motion.trunk_lean))
        seat_front = float(self.pend.joints(np.array(sh), np.array(kn), np.array(ln))["hip"][0]) + SEAT_AHEAD_OF_HIP
        self.model = build_sts_scene(self.human, self.design if self.with_srl else None, self.structure,
                                     self.chair_height, seat_front)
        self.data = mujoco.MjData(self.model)
        self.ref_model = build_sts_scene(self.human, None, self.structure, self.chair_height, seat_front)
        self.ref_data = mujoco.MjData(self.ref_model)
        m = self.model
        self._hq = np.array([m.joint(n).qposadr[0] for n in HUMAN_JOINTS])
        self._hv = np.array([m.joint(n).dofadr[0] for n in HUMAN_JOINTS])
        self._ha = np.array([m.actuator(n + "_motor").id for n in HUMAN_JOINTS])
        if self.with_srl:
            self._sq = np.array([m.joint(n).qposadr[0] for n in SRL_JOINTS])
            self._sv = np.array([m.joint(n).dofadr[0] for n in SRL_JOINTS])
            self._sa = np.array([m.actuator(n + "_motor").id for n in SRL_JOINTS])
            self._srl_peak = m.actuator_ctrlrange[self._sa, 1].copy()
            self._eq = m.equality("srl/brace").id
            self._foot = m.site("srl/foot").id
        else:  # the human alone: actions are accepted and ignored
            self._sq = self._sv = self._sa = np.zeros(0, dtype=int)
            self._srl_peak = np.zeros(0)
        self._hip = m.site("human/hip").id
        self._shin = m.body("human/shin").id
        self._hat = m.body("human/hat").id
        self._rq = np.array([self.ref_model.joint(n).qposadr[0] for n in HUMAN_JOINTS])
        self._rv = np.array([self.ref_model.joint(n).dofadr[0] for n in HUMAN_JOINTS])
        # per-leg strength limits (lower, upper) of the three anatomical joints [N m]
        self._limits = {}
        for side in SIDES:
            rows = []
            for j in EMG_JOINTS:
                tl = self.human.joints[j + SIDE_SUFFIX[side]].torque_limits
                rows.append([-tl[0], tl[1]])
            self._limits[side] = np.array(rows)
        self.emg = EMGProxy(self.human)
        self._emg_ref = EMGProxy(self.human)
        self._emg_idx = {side: np.array([self.emg.joint_names.index(j + SIDE_SUFFIX[side]) for j in EMG_JOINTS])
                         for side in SIDES}
        self._muscle_names = tuple(mu + SIDE_SUFFIX[s] for mu in MUSCLES for s in SIDES)
        self._muscles = np.array([self.emg.index(n) for n in self._muscle_names])
        self._vastus = np.array([i for i, n in enumerate(self._muscle_names) if n.startswith("vastus")])
        self.ref = sts_reference(self.motion, self.dt, duration=duration)
        self.w_h = 2 * np.pi * float(human_bandwidth_hz)
        self._fullM = np.zeros((m.nv, m.nv))
        heel = self.human.dims["foot_heel"]
        self.feet = (-heel, self.human.segments["foot_r"].length - heel)
        self.body_weight = float(sum(self.model.body_mass) * 9.81)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(19,), dtype=np.float64)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

    @property
    def dt(self) -> float:
        return self.model.opt.timestep * self.frame_skip

    # ---------------------------------------------------------------------------- geometry
    def hip_position(self) -> np.ndarray:
        return self.data.site_xpos[self._hip][[0, 2]].copy()

    def com_x(self) -> float:
        return float(self.data.subtree_com[self._shin][0])

    def contact_ik(self, c: float) -> np.ndarray | None:
        """(q2, q3) putting the SRL foot on the floor at x = c from the current posture (IK in the pelvis (HAT)
        frame), None if no branch reaches it. Changes nothing."""
        d = self.data
        ee = self.structure.end_effectors[self.structure.mode("lower").end_effector]
        target_w = np.array([c, 0.0, ee.contact_offset])
        R = d.xmat[self._hat].reshape(3, 3)
        local = R.T @ (target_w - d.xpos[self._hat])
        local[1] = self.structure.mount_position(self.human)[1]
        for branch in (-1, 1):
            q = srl_lower_ik(self.design, self.structure, self.human, local, branch=branch)[0]
            if np.isfinite(q).all():
                return q
        return None

    def _place_srl(self, c: float) -> bool:
        """Put the SRL foot on the floor at x = c (``contact_ik``) and pin it; False if unreachable."""
        d, m = self.data, self.model
        q = self.contact_ik(c)
        if q is None:
            return False
        d.qpos[self._sq] = q
        d.qvel[self._sv] = 0.0
        mujoco.mj_forward(m, d)
        m.eq_data[self._eq, 3:6] = d.site_xpos[self._foot]
        d.eq_active[self._eq] = 1
        return True

    # ---------------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        d = self.data
        mujoco.mj_resetData(self.model, d)
        q0 = self.ref.q[0] + self.np_random.normal(0.0, np.deg2rad(0.5), 3)
        q0[1] = max(q0[1], self.ref.q[0, 1])  # never into the seat
        d.qpos[self._hq] = q0
        if self.with_srl:
            d.qpos[self._sq] = [0.0, 0.0]
            d.eq_active[self._eq] = 0
        mujoco.mj_forward(self.model, d)
        self.k = 0
        self.contact_c = None
        self.braced = False
        self.grf_peak = np.zeros(2)
        self._grf_f = None
        self.emg._lam[:] = 0.0
        self._emg_ref._lam[:] = 0.0
        return self._obs(), {"chair_height": self.chair_height, "seat_off_time": self.ref.seat_off_time}

    def _ref_at(self, k: int):
        k = min(k, len(self.ref.q) - 1)
        return self.ref.q[k], self.ref.qd[k], self.ref.qdd[k]

    def _obs(self) -> np.ndarray:
        d = self.data
        q_ref, _, _ = self._ref_at(self.k)
        t = self.k * self.dt
        srl = np.concatenate([d.qpos[self._sq], d.qvel[self._sv]]) if self.with_srl else np.zeros(4)
        return np.concatenate([d.qpos[self._hq], d.qvel[self._hv], q_ref, srl,
                               [float(self.braced), 0.0 if self.contact_c is None else self.contact_c,
                                t / self.ref.end_time], self.hip_position(), [self.com_x()]]).astype(np.float64)

    def _human_torque(self, k: int | None = None, ref_offset: np.ndarray | None = None) -> np.ndarray:
        """Computed-torque PD to the reference (lumped legs): tau = M (qdd_ref + w^2 e + 2 w de) + bias. Until
        seat-off the chair bears the thighs, so the knee and ankle only hold the posture (PD); their gravity
        and inertia terms blend in over the 0.2 s before seat-off. Support from the SRL shows up as a small
        tracking deviation that lowers the human's torque by the SRL's share. ``k`` (default: the current step)
        picks the reference sample and the seat-off blend, ``ref_offset`` [rad] shifts the reference angles (the
        delayed and noisy scripted humans of `agents.human`)."""
        d, m = self.data, self.model
        k = self.k if k is None else int(k)
        q_ref, qd_ref, qdd_ref = self._ref_at(k)
        if ref_offset is not None:
            q_ref = q_ref + ref_offset
        e, ed = q_ref - d.qpos[self._hq], qd_ref - d.qvel[self._hv]
        mujoco.mj_fullM(m, d, self._fullM)
        M = self._fullM[np.ix_(self._hv, self._hv)]
        acc = qdd_ref + self.w_h**2 * e + 2.0 * self.w_h * ed
        tau = M @ acc + d.qfrc_bias[self._hv] - d.qfrc_passive[self._hv]
        blend = float(np.clip((k * self.dt - self.ref.seat_off_time + 0.2) / 0.2, 0.0, 1.0))
        w = self.w_h * np.sqrt(SEATED_GAIN)
        hold = M[:2, :2] @ (w**2 * e[:2] + 2.0 * w * ed[:2])
        tau[:2] = blend * tau[:2] + (1.0 - blend) * hold
        return tau

    def _legs(self, tau: np.ndarray) -> dict:
        r, l = split_sides(tau, self._limits["right"], self._limits["left"])
        return {"right": r, "left": l}

    def _activations(self, proxy: EMGProxy, legs: dict) -> np.ndarray:
        full = np.zeros(len(proxy.joint_names))
        for side in SIDES:
            full[self._emg_idx[side]] = legs[side]
        return proxy.activations(full)[self._muscles]

    def _unassisted_torque(self) -> np.ndarray:
        """Inverse dynamics of the human alone (chair, no SRL) along its actual motion."""
        d, rm, rd = self.data, self.ref_model, self.ref_data
        rd.qpos[self._rq], rd.qvel[self._rv], rd.qacc[self._rv] = (d.qpos[self._hq], d.qvel[self._hv],
                                                                   d.qacc[self._hv])
        mujoco.mj_inverse(rm, rd)
        return rd.qfrc_inverse[self._rv] - rd.qfrc_passive[self._rv]

    def step(self, action, human_torque: np.ndarray | None = None):
        """Gymnasium step. ``human_torque`` (the lumped ankle, knee, hip torques of both legs [N m]) replaces the
        built-in reference tracking for this step; it is shared between the legs and clipped to each leg's
        strength as the built-in one is (the human agent of `srl_gym.multiagent` drives the same env this way)."""
        a = checked_action(self.env_id, self.action_space, action)
        d = self.data
        if self.contact_c is None:  # phase 1: bracing contact selection
            lo, hi = self.contact_range
            self.contact_c = float(lo + (np.clip(a[0], -1, 1) + 1) / 2 * (hi - lo))
            self.braced = self.with_srl and self._place_srl(self.contact_c)
        tau_r = np.clip(a[1:3], -1, 1) * self._srl_peak if self.braced else np.zeros(len(self._sa))
        legs = self._legs(self._human_torque() if human_torque is None else np.asarray(human_torque, float))
        d.ctrl[self._ha] = legs["right"] + legs["left"]
        d.ctrl[self._sa] = tau_r
        mujoco.mj_step(self.model, d, nstep=self.frame_skip)
        self.k += 1
        if physics_diverged(d):
            return (np.nan_to_num(self._obs()), float(DIVERGENCE_REWARD), True, False,
                    {"physics_diverged": True, "reward_diverged": DIVERGENCE_REWARD})
        act = self._activations(self.emg, legs)
        tau_u = self._unassisted_torque()
        act_u = self._activations(self._emg_ref, self._legs(tau_u))
        mujoco.mj_rnePostConstraint(self.model, d)
        grf_total = float(d.cfrc_int[self._shin][5])  # world -> shin: the feet's vertical ground reaction
        grf = np.full(2, 0.5 * grf_total)  # symmetric legs: each foot carries half (sagittal model)
        # peaks of the 50 ms low-passed force (a force plate's filtered signal; contact impulses do not count)
        a_f = self.dt / (GRF_FILTER_S + self.dt)
        self._grf_f = grf if self._grf_f is None else self._grf_f + a_f * (grf - self._grf_f)
        self.grf_peak = np.maximum(self.grf_peak, self._grf_f)
        q = d.qpos[self._hq]
        t = self.k * self.dt
        standing = bool(t >= self.ref.end_time and q[1] < STAND_KNEE and q[2] < STAND_HIP
                        and self.feet[0] <= self.com_x() <= self.feet[1])
        power = float(np.abs(d.actuator_force[self._sa] * d.qvel[self._sv]).sum())
        terms = {"reward_emg": -self.w["emg"] * float(act[self._vastus].mean()),
                 "reward_power": -self.w["power"] * power / 100.0,
                 "reward_success": self.w["success"] * float(standing)}
        reward = sum_terms(terms)
        names = self._muscle_names
        info = {**terms, "physics_diverged": False, "emg": dict(zip(names, map(float, act))),
                "emg_unassisted": dict(zip(names, map(float, act_u))),
                "grf": {"right": float(grf[0]), "left": float(grf[1])},
                "grf_peak": {"right": float(self.grf_peak[0]), "left": float(self.grf_peak[1])},
                "contact_c": self.contact_c, "braced": self.braced, "standing": standing, "is_success": standing,
                "tau_h": (legs["right"] + legs["left"]).copy(), "tau_r": d.actuator_force[self._sa].copy(),
                "srl_power": power}
        return self._obs(), float(reward), False, False, info
