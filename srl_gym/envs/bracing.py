"""``srl_gym/Bracing-v0``: the SRL braces a crouching worker against the environment (Parietti 2014)."""

from __future__ import annotations

import mujoco
import numpy as np

from srl_gym.envs.base import EMGPair, SRLEnv, check_number, sum_terms
from srl_gym.envs.physics import JointGroup, Physics
from srl_gym.fastmath import clip
from srl_gym.human import make_human
from srl_gym.models.bracing import build_bracing_scene, profile_segments
from srl_gym.statics.bracing import (
    ParietiModel,
    external_load,
    load_bearing_efficiency,
    optimal_srl_torques,
    planar_jacobian,
    srl_ik_to_point,
)


def profile_candidates(segments, hip: np.ndarray, reach: float, k: int) -> np.ndarray:
    """``k`` contact points spread over the parts of the profile within ``reach`` of the hip (Parietti Fig. 5:
    the intersection of the SRL workspace and the environment), shape (k, 2); NaN rows pad when none."""
    pts = []
    for s in segments:
        p0, p1 = np.asarray(s.p0, float), np.asarray(s.p1, float)
        t = np.linspace(0.0, 1.0, 400)[:, None]
        line = p0 + t * (p1 - p0)
        pts.append(line[np.linalg.norm(line - hip, axis=1) <= reach - 1e-6])
    pts = np.concatenate(pts) if pts else np.zeros((0, 2))
    out = np.full((k, 2), np.nan)
    if len(pts):
        idx = np.round(np.linspace(0, len(pts) - 1, k)).astype(int)
        out[:] = pts[idx]
    return out


class BracingPhysics(Physics):
    """Parietti's planar half-body scene (`srl_gym.models.bracing`): the worker's ankle, knee, hip and the SRL's
    wrist, elbow, shoulder (in that order, the order of their torques tau_R), the hand's brace weld."""

    def __init__(self, model: mujoco.MjModel):
        super().__init__(model)
        m, d = self.model, self.data
        self.human = JointGroup(m, d, ("human/ankle", "human/knee", "human/hip"))
        self.srl = JointGroup(m, d, ("srl/wrist", "srl/elbow", "srl/shoulder"))
        self.brace = m.equality("srl/brace").id
        self.hand = m.body("srl/hand").id


class BracingEnv(SRLEnv):
    """Parietti & Asada (2014): a worker holds a crouch; the SRL chooses where to brace, then shares the load.

    Planar sagittal model of half the human-machine system (`srl_gym.models.bracing`): foot fixed, ankle,
    knee and hip hinges, torso + SRL base of 40 kg with its CoM 0.15 m from the hip; a 3-joint SRL arm
    (wrist 30, elbow 40, shoulder 70 N m; links 0.4 m) hangs from the hip. The environment profile
    (``"floor"`` or ``"aircraft"``: floor, hull wall, overhead beam; ``randomize_profile`` moves the wall
    and the beam) gives K candidate contacts, spread over its parts within the SRL's reach.

    The first step *selects the contact*: ``action[0]`` in [-1, 1] picks candidate
    ``round((a0 + 1) / 2 (K - 1))``; the arm is placed there by inverse kinematics (the reach itself is not
    simulated) and its hand is welded to the contact (a gripping, no-slip contact as in Parietti). Every
    later step, ``action[1:4]`` are the wrist, elbow and shoulder torques as fractions of their limits.
    The worker holds the crouch (a stiff posture controller: Parietti's analysis is static); the torque
    the worker must produce is what the SRL leaves: tau_H = J_H^T (F_ext - J_R^-T tau_R) (Parietti eq.
    12) at the braced configuration, so a better contact and better torques lower the human's effort.

    ## Observation (float64, 3 + 3 + 3 + 3 + 1 + 2 + 3K)
    human joint angles and velocities, SRL joint angles and velocities, braced flag, chosen contact
    relative to the hip (x, z), and per candidate (x, z relative to the hip, valid flag).

    ## Action (4, in [-1, 1])
    ``action[0]``: the contact (first step only); ``action[1:4]``: wrist, elbow, shoulder torques as fractions of
    their limits. Only ``action_mode="torque"``: the braced arm is a static closed chain (its torques, not its
    positions, set the load share; Parietti's analysis is static), so position modes have nothing to track.

    ## Reward
    ``reward_human`` = -w_human ||tau_H||^2 / ``torque_scale``, ``reward_robot`` = -w_robot ||tau_R||^2 /
    ``torque_scale`` (default 10^4 N^2 m^2), ``reward_emg`` = -w_emg x mean activation of the leg muscles (EMG proxy
    of the right leg).

    ## Starting state
    The crouch ``posture_deg`` (Parietti's alpha_1H, alpha_2H, beta), the SRL hanging (shoulder at -90 deg from the
    torso + U(-0.05, 0.05) rad), unbraced; with ``randomize_profile`` a new wall (x in [0.4, 0.9] m) and beam
    (z in [0.9, 1.3] m).

    ## Episode end
    Truncation at the registered limit (100 steps = 1 s); termination if the physics diverges.
    ``info``: ``tau_h``, ``tau_r`` [N m], ``contact``, ``eta`` (load-bearing efficiency, eqs. 6-8),
    ``tau_h_sq``, ``emg`` (the right leg's muscles) and ``tau_unassisted`` (the leg torques the same human needs in
    the crouch without the SRL: its own weight, J_H^T F_ext(mass_human), Parietti's first Table I column; the static
    model is this env's inverse dynamics; with the default ``unassisted_emg="episode"`` the record
    ``unassisted_state`` (the crouch) instead, the torques computed from it in ``episode_metrics``).

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``posture_deg`` | config (150, 60, 45) | alpha_1H, alpha_2H, beta_torso [deg] |
    | ``profile`` | ``"floor"`` | ``"floor"`` or ``"aircraft"`` |
    | ``randomize_profile`` | False | move the wall and beam at every reset |
    | ``n_candidates`` | 16 | K contact candidates, [2, 256] |
    | ``human_weight``, ``robot_weight``, ``emg_weight`` | 1, 0.1, 0.5 | reward weights |
    | ``torque_scale`` | 1e4 | squared-torque normaliser [N^2 m^2] |
    | ``hold_stiffness``, ``hold_damping`` | 2000, 100 | the worker's posture hold [N m/rad, N m s/rad] |
    | ``frame_skip`` | 5 | physics steps (2 ms) per env step |
    | ``action_mode`` | ``"torque"`` | only ``"torque"`` (see Action) |
    | ``robot`` | ``"srl_parietti2014"`` | Parietti's model config |
    | ``unassisted_emg`` | ``"episode"`` | ``"episode"``, ``"torque"`` or ``"step"`` (see Info) |
    | ``emg_model`` | ``"torque_share"`` | ``"torque_share"`` only (the crouch's angles are not mapped onto MyoLeg) |
    | ``render_mode``, ``width``, ``height``, ``camera_name`` | None, 480, 360, ``"side"`` | rendering |

    ## Version history
    - v0: initial version; the env-layer release changed the unassisted reference from the braced worker's load
      without help (the SRL's weight included) to the worker alone (its own weight), reset the EMG warm start at
      every reset (reseeding is now bit-exact) and kept the trajectories.
      The speed release (issue 17) computes the unassisted reference only when asked: by default ``info`` carries
      ``unassisted_state`` and ``episode_metrics`` computes the torques and activations from it (same values);
      ``unassisted_emg="torque"`` keeps the per-step ``tau_unassisted`` of before.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/Bracing-v0"
    ACTION_MODES = ("torque",)
    TAU_H_LABELS = ("tau_1H (ankle)", "tau_2H (knee)", "tau_3H (hip)")

    def __init__(self, posture_deg: tuple[float, float, float] | None = None, profile: str = "floor",
                 randomize_profile: bool = False, n_candidates: int = 16, frame_skip: int = 5,
                 human_weight: float = 1.0, robot_weight: float = 0.1, emg_weight: float = 0.5,
                 torque_scale: float = 1e4, hold_stiffness: float = 2000.0, hold_damping: float = 100.0,
                 render_mode: str | None = None, width: int = 480, height: int = 360, camera_name: str = "side",
                 robot: str = "srl_parietti2014", action_mode: str = "torque", unassisted_emg: str = "episode",
                 emg_model: str = "torque_share"):
        eid = self.env_id
        self._check_common(render_mode=render_mode, frame_skip=frame_skip, width=width, height=height,
                           camera_name=camera_name, action_mode=action_mode, unassisted_emg=unassisted_emg,
                           emg_model=emg_model)
        self.K = check_number(eid, "n_candidates", n_candidates, 2, 256, integer=True)
        if profile not in ("floor", "aircraft"):
            raise ValueError(f"{eid}: profile must be 'floor' or 'aircraft', got {profile!r}")
        self.w = {k: check_number(eid, f"{k}_weight", v, 0.0, 1e6)
                  for k, v in (("human", human_weight), ("robot", robot_weight), ("emg", emg_weight))}
        self.torque_scale = check_number(eid, "torque_scale", torque_scale, 0.0, 1e12, low_open=True)
        self.hold = (check_number(eid, "hold_stiffness", hold_stiffness, 0.0, 1e6, low_open=True),
                     check_number(eid, "hold_damping", hold_damping, 0.0, 1e5))
        self.pm = ParietiModel.load(robot)
        if posture_deg is not None:
            try:
                angles = [float(v) for v in posture_deg]
            except (TypeError, ValueError):
                raise ValueError(f"{eid}: posture_deg must be three angles (alpha_1H, alpha_2H, beta) [deg], "
                                 f"got {posture_deg!r}") from None
            if len(angles) != 3:
                raise ValueError(f"{eid}: posture_deg must be three angles [deg], got {posture_deg!r}")
            for name, v, lo, hi in zip(("alpha_1H", "alpha_2H", "beta_torso"), angles, (0, 0, 0), (180, 180, 90)):
                check_number(eid, f"posture_deg {name}", v, lo, hi)
            posture_deg = angles
        self.posture = self.pm.posture(*(posture_deg or (None, None, None)))
        J_H = self.pm.J_H(self.posture)
        if abs(np.linalg.det(J_H)) < 1e-6:
            raise ValueError(f"{eid}: posture_deg {np.rad2deg(self.posture).round(1).tolist()} puts the human leg at a "
                             f"singular configuration (straight knee, det J_H = {np.linalg.det(J_H):.2e}); bend the "
                             f"knee (alpha_2H in (0, 180) deg)")
        # the crouch is fixed for the env's life: its Jacobian, load, hip point and joint angles are computed once
        self._J_H = J_H
        self._F_ext = external_load(self.pm.mass_total, self.pm.d_w, self.posture[2], self.pm.g)
        self._hip = self.pm.hip(self.posture)
        a1, a2, beta = self.posture
        self._crouch = np.array([a1, a2, beta - a1 - a2])
        self._placements: dict[bytes, tuple[float, float] | None] = {}
        self.profile, self.randomize_profile = profile, bool(randomize_profile)
        self.tau_max = np.asarray(self.pm.srl_tau_max, float)  # wrist, elbow, shoulder
        human = make_human()
        self.emg = EMGPair(human, ("ankle_flex_r", "knee_flex_r", "hip_flex_r"),
                           tuple(m + "_r" for m in ("soleus", "medial_gastrocnemius", "tibialis_anterior",
                                                   "vastus_lateralis", "rectus_femoris", "hamstrings",
                                                   "gluteus_maximus", "iliopsoas")))
        self._build(profile_segments(profile))
        self._setup(15 + 3 * self.K, 4)

    def _build(self, segments) -> None:
        self.segments = segments
        self.physics = BracingPhysics(build_bracing_scene(self.pm, segments))
        self.actuation = None  # torques go straight to the motors (see Action)
        self._drop_renderer()

    # ------------------------------------------------------------------------------ helpers
    def hip(self) -> np.ndarray:
        return self._hip.copy()

    def human_joint_posture(self) -> np.ndarray:
        """The crouch as the model's ankle, knee, hip angles [rad]."""
        return self._crouch.copy()

    def _srl_jacobian(self):
        """J_R from the SRL's current angles, as a chain grounded at the contact (Parietti App. A)."""
        if self.contact is None:
            return None
        q = self.physics.srl.q  # wrist, elbow, shoulder
        beta = self.posture[2]
        phi_u = beta + q[2]  # hip -> elbow, absolute
        phi_l = phi_u + q[1]  # elbow -> hand, absolute
        a1 = phi_l + np.pi  # contact -> elbow
        a2 = (phi_u + np.pi) - a1  # elbow -> hip, relative
        return planar_jacobian(self.pm.srl_links, a1, a2)

    def _place_arm(self, contact: np.ndarray) -> bool:
        """Put the SRL hand on ``contact`` (elbow away from the body) and weld it there."""
        key = np.asarray(contact, float).tobytes()
        if key not in self._placements:  # the crouch is fixed, so a contact's placement is too (computed once)
            if len(self._placements) > 1024:
                self._placements.clear()
            self._placements[key] = self._arm_placement(contact)
        angles = self._placements[key]
        if angles is None:
            return False
        p = self.physics
        d = p.data
        d.qpos[p.srl.qadr[2]], d.qpos[p.srl.qadr[1]] = angles
        d.qpos[p.srl.qadr[0]] = 0.0
        mujoco.mj_forward(self.model, d)
        hand = p.hand
        eqd = self.model.eq_data[p.brace]
        # weld data (checked against mujoco 4.0.1): anchor in body2 (= world) coordinates (3), relpos in
        # body1's frame (3), relquat (4), torquescale (1). The weld holds xpos1 + R1 relpos = anchor and
        # q1 * relquat = q2, so anchor = the hand's position and relquat = conj(the hand's orientation).
        q = d.xquat[hand]
        eqd[:] = 0.0
        eqd[0:3] = d.xpos[hand]
        eqd[6:10] = [q[0], -q[1], -q[2], -q[3]]
        eqd[10] = 1.0
        d.eq_active[p.brace] = 1
        return True

    def _arm_placement(self, contact: np.ndarray) -> tuple[float, float] | None:
        """(shoulder, elbow) angles putting the hand on ``contact`` with the elbow branch that needs the least human
        torque (eq. 12 with the optimal tau_R), None out of reach."""
        sols = srl_ik_to_point(self.pm.srl_links, contact, self._hip)
        if not sols:
            return None
        beta = self.posture[2]
        best = None
        for a1, a2 in sols:  # contact -> elbow -> hip
            elbow = contact + self.pm.srl_links[0] * np.array([np.cos(a1), np.sin(a1)])
            phi_u = np.arctan2(*(elbow - self._hip)[::-1])
            phi_l = np.arctan2(*(contact - elbow)[::-1])
            cand = (phi_u - beta, phi_l - phi_u)
            J = planar_jacobian(self.pm.srl_links, a1, a2)
            _, th = self.solve_torques(J)
            if best is None or th @ th < best[0]:
                best = (th @ th, cand)
        return best[1]

    @staticmethod
    def _to_anatomical(tau: np.ndarray) -> np.ndarray:
        """Parietti's (tau_1H, tau_2H, tau_3H) -> our (ankle dorsiflexion, knee flexion, hip flexion) torques.

        Parietti's worker faces -x (knee ahead of the ankle at alpha_1H = 150 deg) and his torques turn the
        distal segment counter-clockwise; mirrored to a worker facing +x: ankle +tau_1H, knee -tau_2H,
        hip +tau_3H (the crouch then needs plantarflexion, knee and hip extension, as it should).
        """
        return np.array([tau[0], -tau[1], tau[2]])

    def solve_torques(self, J_R, tau_r=None):
        """(tau_R, tau_H): tau_H = J_H^T (F_ext - J_R^-T tau_R) (Parietti eq. 12); tau_R optimal under the torque
        limits (eqs. 12-14) if not given."""
        J_H, F = self._J_H, self._F_ext
        if tau_r is None:
            if J_R is self.J_R:  # the braced chain's optimum is fixed: computed once per contact
                if self._optimal is None:
                    self._optimal = optimal_srl_torques(J_H, J_R, F, self.tau_max)
                return tuple(x.copy() for x in self._optimal)
            return optimal_srl_torques(J_H, J_R, F, self.tau_max)
        if J_R is self.J_R and self._tau_map is not None:  # the braced chain's map, formed once per contact
            c0, A = self._tau_map
            return tau_r, c0 - A.dot(tau_r)
        return tau_r, J_H.T.dot(F - np.linalg.solve(J_R.T, tau_r))

    # ------------------------------------------------------------------------------ gym API
    def _reset_task(self, options: dict) -> dict:
        if self.randomize_profile:
            self._build(profile_segments("aircraft", wall_x=float(self.np_random.uniform(0.4, 0.9)),
                                         beam_z=float(self.np_random.uniform(0.9, 1.3))))
        p = self.physics
        mujoco.mj_resetData(p.model, p.data)
        p.data.qpos[p.human.qadr] = self.human_joint_posture()
        p.data.qpos[p.srl.qadr[2]] = -np.pi / 2 - self.posture[2] + self.np_random.uniform(-0.05, 0.05)
        p.data.eq_active[p.brace] = 0
        mujoco.mj_forward(p.model, p.data)
        self.candidates = profile_candidates(self.segments, self.hip(), sum(self.pm.srl_links), self.K)
        self.contact = None
        self.J_R = None
        self._tau_map = None
        self._optimal = None
        self._eta = None
        self.tau_r = np.zeros(3)
        self.tau_h = self._J_H.T.dot(self._F_ext)
        hip = self._hip
        self._cand_obs = np.column_stack([np.nan_to_num(self.candidates - hip, nan=0.0),
                                          np.isfinite(self.candidates[:, 0]).astype(float)]).ravel()
        return {"candidates": self.candidates.copy()}

    def _get_obs(self) -> np.ndarray:
        p = self.physics
        d, h, s = p.data, p.human, p.srl
        o = self._obs_buf  # filled in place, returned as a copy
        o[0:3] = d.qpos[h.qsl]
        o[3:6] = d.qvel[h.vsl]
        o[6:9] = d.qpos[s.qsl][::-1]  # shoulder, elbow, wrist as the observation has always listed the SRL joints
        o[9:12] = d.qvel[s.vsl][::-1]
        if self.contact is None:
            o[12:15] = 0.0
        else:
            o[12] = 1.0
            o[13:15] = self.contact - self._hip
        o[15:] = self._cand_obs
        return o.copy()

    def candidate_index(self, a0: float) -> int:
        """The candidate ``action[0]`` picks: round((a0 + 1) / 2 (K - 1)), moved to the nearest valid one."""
        valid = np.flatnonzero(np.isfinite(self.candidates[:, 0]))
        k = int(clip(np.round((a0 + 1) / 2 * (self.K - 1)), 0, self.K - 1))
        return int(valid[np.argmin(np.abs(valid - k))]) if valid.size else -1

    def _control(self, a: np.ndarray) -> None:
        p = self.physics
        d = p.data
        if self.contact is None:
            k = self.candidate_index(a[0])
            if k >= 0 and self._place_arm(self.candidates[k]):
                self.contact = self.candidates[k].copy()
                self.J_R = self._srl_jacobian()
                self._optimal = None
                # eq. 12 is affine in tau_R for the fixed braced chain: tau_H = J_H^T F_ext - J_H^T J_R^-T tau_R
                self._tau_map = (self._J_H.T @ self._F_ext, self._J_H.T @ np.linalg.inv(self.J_R.T))
        tau_r = clip(a[1:4], -1, 1) * self.tau_max if self.contact is not None else np.zeros(3)
        if self.contact is not None:
            self.tau_r, self.tau_h = self.solve_torques(self.J_R, tau_r)
        # The worker holds the crouch (a stiff posture controller: the kinematic abstraction of Parietti's
        # static analysis); the SRL applies tau_R through the welded, closed chain. tau_H is the static
        # torque the worker needs given tau_R (eq. 12), at the braced configuration.
        kp, kd = self.hold
        h = p.human
        d.ctrl[h.act] = kp * (self._crouch - d.qpos[h.qsl]) - kd * d.qvel[h.vsl] + d.qfrc_bias[h.vsl]
        d.ctrl[p.srl.act] = self.tau_r  # wrist, elbow, shoulder

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        act = self._act
        terms = {
            "reward_human": -self.w["human"] * float(self.tau_h.dot(self.tau_h)) / self.torque_scale,
            "reward_robot": -self.w["robot"] * float(self.tau_r.dot(self.tau_r)) / self.torque_scale,
            "reward_emg": -self.w["emg"] * float(act.sum()) / len(act),
        }
        if self.contact is not None and self._eta is None:
            self._eta = load_bearing_efficiency(self.J_R, self._J_H)
        return sum_terms(terms), terms

    def _effort_torque(self) -> np.ndarray:
        return self._to_anatomical(self.tau_h)

    def unassisted_state(self) -> np.ndarray:
        return np.array(self.posture, dtype=float)

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """The worker alone holding the crouch (its own weight): J_H^T F_ext(mass_human), anatomical signs [N m]
        (of the current posture, or of a recorded one)."""
        posture = self.posture if state is None else np.asarray(state, float)
        return self._to_anatomical(self.pm.human_only(posture))

    def _get_info(self) -> dict:
        return {"tau_h": self.tau_h.copy(), "tau_r": self.tau_r.copy(), "tau_h_sq": float(self.tau_h.dot(self.tau_h)),
                "contact": None if self.contact is None else self.contact.copy(), "eta": self._eta}

    def episode_metrics(self, infos: list[dict]) -> dict:
        out = super().episode_metrics(infos)
        sq = [i["tau_h_sq"] for i in infos if "tau_h_sq" in i]
        if sq:
            out["tau_h_sq_mean"] = float(np.mean(sq))
        last = infos[-1] if infos else {}
        if last.get("eta") is not None:
            out["eta"] = float(last["eta"])
        return out
