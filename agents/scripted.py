"""Scripted controllers with SB3's ``predict()`` signature (``PolicyPredictor``), so
``stable_baselines3.common.evaluation.evaluate_policy`` treats them like learned policies.

They are *privileged*: built around one env, they read its state through the env's public accessors (its
``physics`` object, `srl_gym.envs.physics`, and the task's own public methods: the analytic kinematics of the
current design, the object pose), as classical model-based controllers would. ``srl_gym.registration.SCRIPTED``
names the controller of each env id (`srl_gym.policy.scripted_controller` builds it).

They command the env's ``action_mode``: every controller supports ``"torque"``; the ones that track joint set points
(IKGraspAgent, HandoverSRLAgent, GaitReplayAgent, WELiBotPDAgent) also ``"joint_pd"``, where the set point itself is
the action and the env's PD loop does the tracking.
"""

from __future__ import annotations

import math

import numpy as np

from srl_gym.kinematics import joint_positions, single_pose, srl_chain
from srl_gym.policy import ScriptedPolicy, joint_inertia, joint_inertia_block, require_action_mode

__all__ = ["ScriptedPolicy", "joint_inertia", "IKGraspAgent", "HandoverSRLAgent", "AnalyticBracingAgent",
           "WELiBotPDAgent", "STSSupportAgent", "GaitReplayAgent"]


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products a_i x b (b (3,) or (n, 3)) of small arrays, without ``np.cross``'s axis handling."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


class IKGraspAgent(ScriptedPolicy):
    """Reach-and-grasp for GraspReach: damped-least-squares IK on the SRL's analytic kinematics, PID
    torques with gravity compensation, gripper pressure on contact, then lift.

    Phases: well above the object (``high``) -> just above it (``approach``) -> onto its top
    (``descend``) -> pressure on, hold (``grip``) -> up by the env's lift height plus a margin
    (``lift``). The lifted posture is planned globally (nearest Monte-Carlo samples of the workspace
    whose straight joint-space path from the current posture clears the table and the shelf, refined),
    the approach and grasp postures by local IK from it; the controller moves between them with a
    rate-limited set point.
    """

    def __init__(self, env, bandwidth_hz: float = 2.0, clearance: float = 0.06, grip_time: float = 0.2,
                 orientation_weight: float = 0.3, max_speed: float = 1.2, line_speed: float = 0.2):
        super().__init__(env)
        require_action_mode(self, ("torque", "joint_pd"))
        self.max_speed, self.line_speed = max_speed, line_speed
        self.w = 2 * np.pi * bandwidth_hz
        self.clearance, self.grip_time, self.orientation_weight = clearance, grip_time, orientation_weight
        self._design = None
        self.reset()

    def reset(self) -> None:
        self.phase = "high"
        self.t_phase = 0.0
        self.q_des = None
        self.q_cmd = None
        self.q_plan = None
        self._line = None
        self.integral = np.zeros(4)
        self.lift_target = None

    def _chain(self):
        e = self.env
        if self._design is not e.design:
            self._design = e.design
            self.chain = srl_chain(e.design, e.structure, e.human, "upper")
            self._world = np.array([0.0, 0.0, e.human.pelvis_height])
        return self.chain

    def ik(self, target: np.ndarray, q0: np.ndarray, iters: int = 8, damping: float = 0.05) -> np.ndarray:
        """Joint angles putting the tip on ``target`` (world), last link pointing down as a soft goal.

        Damped least squares on the analytic point Jacobian; the last link's direction v (Jacobian rows
        omega'_k x v: every joint turns it) is pulled down in the null space of the position task.
        Warm-started from the previous solution, so a few iterations per step suffice.
        """
        ch = self._chain()
        q = q0.copy()
        down = np.array([0.0, 0.0, -1.0])
        ridge = damping**2 * np.eye(3)
        eye = np.eye(len(q))
        mid = 0.5 * (ch.lower + ch.upper)
        span2 = (ch.upper - ch.lower) ** 2
        for _ in range(iters):
            jp, w = single_pose(ch, q)  # joint points (5, 3), current axes (4, 3)
            v = jp[-1] - jp[-2]
            v = v / math.sqrt(v @ v)
            J = _cross_rows(w, jp[-1] - jp[:-1]).T  # (3, 4) point Jacobian
            Jd = _cross_rows(w, v).T  # (3, 4) direction Jacobian
            err = target - (jp[-1] + self._world)
            J_pinv = J.T @ np.linalg.inv(J @ J.T + ridge)
            dq = J_pinv @ err  # position first
            null = eye - J_pinv @ J  # the orientation goal acts in the null space only
            away = -(q - mid) / span2  # gradient of the distance from the middle of the ranges
            dq = dq + null @ (self.orientation_weight * (Jd.T @ (down - v)) + 0.05 * away)
            q = np.minimum(np.maximum(q + np.minimum(np.maximum(dq, -0.3), 0.3), ch.lower), ch.upper)
            if err @ err < 1e-8:
                break
        return q

    def plan(self, target: np.ndarray, q_now: np.ndarray, k: int = 12) -> np.ndarray:
        """Global IK: refine the ``k`` Monte-Carlo samples whose tips are nearest ``target`` and keep the
        accurate solution whose last link points most downward (approach from above); deterministic."""
        ch = self._chain()
        if getattr(self, "_samples_for", None) is not ch:
            rng = np.random.default_rng(0)
            q_s = ch.sample(40_000, rng)
            jp = joint_positions(ch, q_s)[0] + self._world
            # keep postures that reach from above: every joint above the target's surface + clearance
            self._q_samples, self._jp = q_s, jp
            self._samples_for = ch
        high = np.all(self._jp[:, :-1, 2] >= target[2] - 0.02, axis=1)
        pool = np.flatnonzero(high) if high.sum() >= k else np.arange(len(self._q_samples))
        near = pool[np.argsort(np.linalg.norm(self._jp[pool, -1] - target, axis=1))[: 4 * k]]
        near = [i for i in near if self._path_clear(q_now, self._q_samples[i])][:k] or list(near[:k])
        best, best_score = q_now, np.inf
        for i in near:
            q = self.ik(target, self._q_samples[i], iters=40)
            jp = joint_positions(ch, q[None])[0, 0]
            err = np.linalg.norm(jp[-1] + self._world - target)
            v = (jp[-1] - jp[-2]) / np.linalg.norm(jp[-1] - jp[-2])
            margin = np.min(np.minimum(q - ch.lower, ch.upper - q) / (ch.upper - ch.lower))
            # accurate first; then gripper pointing down and away from joint limits
            score = err + (0.02 * (1.0 + v[2]) + 0.05 * max(0.0, 0.1 - margin) if err < 0.005 else 1.0)
            if score < best_score:
                best, best_score = q, score
        return best

    def _obstacles(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Axis-aligned boxes (lo, hi) of the table and the shelf, grown by the link radius + 2 cm."""
        return self.env.physics.obstacle_boxes(0.035)

    def _path_clear(self, q0: np.ndarray, q1: np.ndarray, n: int = 8) -> bool:
        """True if the straight joint-space move q0 -> q1 keeps the limb's joints and link midpoints out
        of the table and shelf boxes."""
        ch = self._chain()
        qs = q0 + np.linspace(0.0, 1.0, n)[:, None] * (q1 - q0)
        jp = joint_positions(ch, qs)[0] + self._world  # (n, 5, 3)
        pts = np.concatenate([jp, 0.5 * (jp[:, 1:] + jp[:, :-1])], axis=1).reshape(-1, 3)
        for lo, hi in self._obstacles():
            if np.any(np.all((pts > lo) & (pts < hi), axis=1)):
                return False
        return True

    def _reach(self, target: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """Local IK from ``q0`` (its residual is kept in ``reach_error``)."""
        q = self.ik(target, q0, iters=100)
        self.reach_error = np.linalg.norm(joint_positions(self._chain(), q[None])[0, 0, -1] + self._world - target)
        return q

    def _act(self, obs: np.ndarray) -> np.ndarray:
        from srl_gym.envs.grasp_reach import object_half_height

        e = self.env
        p = e.physics
        q, qd = p.srl.q, p.srl.qd
        obj = e.object_position()
        top = obj + np.array([0.0, 0.0, object_half_height(e.target)])
        touching = obs[19] > 0.5
        tip = p.ee_position()
        self.t_phase += e.dt
        pressure = -1.0
        phase0 = self.phase
        if self.phase == "high":  # well above the object first, so the limb clears table and object
            target = top + np.array([0.0, 0.0, self.clearance + 0.15])
            if np.linalg.norm(tip - target) < 0.04 or self.t_phase > 2.5:
                self.phase, self.t_phase = "approach", 0.0
        if self.phase == "approach":
            target = top + np.array([0.0, 0.0, self.clearance])
            settled = np.linalg.norm(tip - target) < 0.015 and np.abs(qd).max() < 0.2
            if settled or self.t_phase > 1.5:
                self.phase, self.t_phase = "descend", 0.0
        if self.phase == "descend":
            target = top + np.array([0.0, 0.0, 0.003])
            if touching or self.t_phase > 1.0:
                self.phase, self.t_phase = "grip", 0.0
        if self.phase == "grip":
            target = top + np.array([0.0, 0.0, 0.003])
            pressure = 1.0
            if self.t_phase > self.grip_time:
                self.phase, self.t_phase = "lift", 0.0
                self.lift_target = top + np.array([0.0, 0.0, e.lift_height + 0.07])
        if self.phase == "lift":
            target = self.lift_target
            pressure = 1.0
        if self.q_plan is None:
            # plan the lifted posture globally, then the approach and grasp postures from it by local
            # IK: all three lie on one branch of the IK, and the lift is a short joint-space move
            up = np.array([0.0, 0.0, 1.0])
            q_lift = self.plan(top + (e.lift_height + 0.07) * up, q)
            q_high = self._reach(top + (self.clearance + 0.15) * up, q_lift)
            q_above = self._reach(top + self.clearance * up, q_lift)
            q_grasp = self._reach(top + 0.003 * up, q_above)
            self.q_plan = {"high": q_high, "approach": q_above, "descend": q_grasp, "grip": q_grasp,
                           "lift": q_lift}
        if self.phase in ("high", "approach"):
            self.q_des = self.q_plan[self.phase]  # joint-space moves between planned postures
        else:
            # straight Cartesian line from where the phase started, tracked by warm-started IK
            if self.phase != phase0 or self._line is None:
                self._line = (tip.copy(), target.copy(), self.q_des.copy())
            start, goal, _ = self._line
            frac = min(1.0, self.t_phase * self.line_speed / max(np.linalg.norm(goal - start), 1e-6))
            self.q_des = self.ik(start + frac * (goal - start), self.q_des, iters=10)
        return np.concatenate([self._joint_torques(q, qd), [pressure]]).astype(np.float32)

    def _joint_torques(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """q1..q4 actions tracking ``self.q_des``: a rate-limited set point and PID with gravity compensation
        (``"torque"``), or that set point itself (``"joint_pd"``: the env's PD tracks it)."""
        e = self.env
        srl = e.physics.srl
        # rate-limited set point toward the IK solution, so the limb moves smoothly (max_speed rad/s)
        if self.q_cmd is None:
            self.q_cmd = q.copy()
        self.q_cmd = self.q_cmd + np.clip(self.q_des - self.q_cmd, -self.max_speed * e.dt, self.max_speed * e.dt)
        if e.action_mode == "joint_pd":
            return e.actuation.normalized_targets(self.q_cmd)
        err = self.q_cmd - q
        # integral action removes the steady error of loads the bias term does not see (a held object)
        self.integral = np.clip(self.integral + err * e.dt, -0.2, 0.2)
        # computed torque with the SRL block of the joint-space inertia: per-joint (diagonal) gains held for the
        # env step over-damp the coupled shoulder-elbow mode, which then flips sign every step (a limit cycle)
        acc = self.w**2 * err - 2.0 * self.w * qd + 0.5 * self.w**3 * self.integral
        tau = joint_inertia_block(e.model, e.data, srl.vadr) @ acc + srl.bias
        return np.clip(tau / srl.peak, -1.0, 1.0)


class HandoverSRLAgent(IKGraspAgent):
    """Grasp (IKGraspAgent's phases up to the lift), then hand the object to the human (`HandoverEnv`).

    After ``lift_time`` s of lift: ``carry`` the object above the human's moving hand (``carry_height`` above
    where it is put down), ``place`` it down onto the hand until they touch, hold it there (``handoff``) until the
    human's grip has been closed for ``handoff_time`` s, ``release`` the gripper and ``retreat`` upward. The IK
    goal follows the moving hand at most ``line_speed`` m/s; the torques are IKGraspAgent's PID. ``clearance``
    (above the object before the descent) is 10 cm, not IKGraspAgent's 6: the joint-space approach overshoots
    downward by up to 5 cm and knocked objects near the table's edge off it.
    """

    def __init__(self, env, lift_time: float = 0.6, carry_height: float = 0.06, handoff_time: float = 0.2,
                 release_time: float = 0.3, clearance: float = 0.10, **kwargs):
        super().__init__(env, clearance=clearance, **kwargs)
        self.lift_time, self.carry_height = lift_time, carry_height
        self.handoff_time, self.release_time = handoff_time, release_time

    def reset(self) -> None:
        super().reset()
        self._goal = None

    def _put_down_tip(self) -> np.ndarray:
        """Gripper tip position that rests the held object's bottom on the hand: the object's centre goes above the
        hand's top by its half height, the tip keeps its measured offset from the object (a grasp need not be
        centred on the object's top)."""
        from srl_gym.envs.grasp_reach import object_half_height

        e = self.env
        obj_goal = e.hand_top() + np.array([0.0, 0.0, object_half_height(e.target) + 0.003])
        return e.physics.ee_position() + obj_goal - e.object_position()

    def _act(self, obs: np.ndarray) -> np.ndarray:
        e = self.env
        grasping = self.phase in ("high", "approach", "descend", "grip")
        if grasping or (self.phase == "lift" and self.t_phase < self.lift_time):
            return super()._act(obs)
        p = e.physics
        q, qd = p.srl.q, p.srl.qd
        tip = p.ee_position()
        self.t_phase += e.dt
        down = self._put_down_tip()
        pressure = 1.0
        if self.phase == "lift":
            self.phase, self.t_phase, self._goal = "carry", 0.0, tip.copy()
        if self.phase == "carry":
            target = down + np.array([0.0, 0.0, self.carry_height])
            if np.linalg.norm(tip - target) < 0.02 or self.t_phase > 3.0:
                self.phase, self.t_phase = "place", 0.0
        if self.phase == "place":
            target = down - np.array([0.0, 0.0, 0.01])  # a little into the hand: contact, then the grip holds
            if e.object_touches_hand() or self.t_phase > 1.5:
                self.phase, self.t_phase = "handoff", 0.0
        if self.phase == "handoff":
            target = down
            if e.object_in_hand():
                if self.t_phase > self.handoff_time:
                    self.phase, self.t_phase = "release", 0.0
            else:
                self.t_phase = 0.0
        if self.phase == "release":
            target, pressure = down, -1.0
            if self.t_phase > self.release_time:
                self.phase, self.t_phase = "retreat", 0.0
        if self.phase == "retreat":
            target, pressure = down + np.array([0.0, 0.05, 0.12]), -1.0
        step = self.line_speed * e.dt
        self._goal = self._goal + np.clip(target - self._goal, -step, step)
        self.q_des = self.ik(self._goal, self.q_des, iters=10)
        return np.concatenate([self._joint_torques(q, qd), [pressure]]).astype(np.float32)


class AnalyticBracingAgent(ScriptedPolicy):
    """Parietti's optimal bracing for Bracing-v0: on the first step the candidate contact minimising
    ||tau_H||^2 (ties: least ||tau_R||^2), then the torque-limited optimal SRL torques (Parietti §IV-C)."""

    def __init__(self, env):
        super().__init__(env)
        require_action_mode(self, ("torque",))

    def _act(self, obs: np.ndarray) -> np.ndarray:
        e = self.env
        if e.contact is None:
            best, best_key = 0, None
            for k, c in enumerate(e.candidates):
                if not np.isfinite(c[0]):
                    continue
                for sol in e.pm.brace_at(e.posture, c):
                    key = (round(sol["tau_h_sq"], 6), sol["tau_r_sq"])
                    if best_key is None or key < best_key:
                        best, best_key = k, key
            a0 = 2.0 * best / (e.K - 1) - 1.0
            return np.array([a0, 0.0, 0.0, 0.0], dtype=np.float32)
        tau_r, _ = e.solve_torques(e.J_R)
        return np.concatenate([[0.0], tau_r / e.tau_max]).astype(np.float32)


class WELiBotPDAgent(ScriptedPolicy):
    """The paper's controller (Jiang et al. 2025, Fig. 12): inverse kinematics of the desired cuff trajectory
    (eqs. 24-28) and a PD on the three active joints, tau = Kp (theta_d - theta) + Kd (dtheta_d - dtheta), with
    dtheta_d = J^-1 dx_d from the mechanism's Jacobian. Gains in N m/rad and N m s/rad (slider 1, A_1, slider 2)."""

    def __init__(self, env, kp=(1500.0, 1500.0, 1500.0), kd=(5.0, 5.0, 5.0)):
        super().__init__(env)
        require_action_mode(self, ("torque", "joint_pd"))
        self.bot = self.env.bot
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)
        self.tau_max = np.asarray(self.bot.p.torque_limits, float)

    def _act(self, obs: np.ndarray) -> np.ndarray:
        th, thd = obs[0:3], obs[3:6]
        p_ref, v_ref = obs[12:15], obs[15:18]
        th_d = self.bot.inverse(p_ref)
        if not np.isfinite(th_d).all():
            return np.zeros(3, dtype=np.float32)
        if self.env.action_mode == "joint_pd":
            return self.env.actuation.normalized_targets(th + np.angle(np.exp(1j * (th_d - th)))).astype(np.float32)
        J = self.bot.jacobian(th_d)[:3]
        thd_d = np.linalg.solve(J, v_ref)
        tau = self.kp * np.angle(np.exp(1j * (th_d - th))) + self.kd * (thd_d - thd)
        return np.clip(tau / self.tau_max, -1.0, 1.0).astype(np.float32)


class STSSupportAgent(ScriptedPolicy):
    """Sit-to-stand support from statics (Huo §IV-C-3/4, Fig. 21; Parietti eq. 1): brace at the design's contact
    offset c (``contact="design"``) or at the c of largest static braced force F_H (``contact="statics"``) among
    those whose foot stays within the leg's reach over the whole reference rise (`SitToStandEnv.contact_reach`; a
    rigidly fixed foot out of reach pulls the pelvis down; with none, it does not brace), then push the pelvis up
    with tau = J^T f, f = F u the force the SRL foot presses into the floor (J: the foot's Jacobian w.r.t. q2, q3 in
    the pelvis-fixed chain), F = ``support_bw`` body weights x a profile that rises to
    1 at seat-off and falls to 0 as the hip reaches its standing height, scaled down to the motors' peak
    torques. The direction u follows ``rule`` (`srl_gym.statics.sts.support_direction`; default: the rule of the
    static F_H, ``STSForceModel().rule``)."""

    def __init__(self, env, support_bw: float = 0.5, contact: str = "statics", rule: str | None = None):
        super().__init__(env)
        require_action_mode(self, ("torque",))
        if contact not in ("design", "statics"):
            raise ValueError(f"contact must be 'design' or 'statics', got {contact!r}")
        from srl_gym.statics.sts import PUSH_RULES, STSForceModel

        rule = STSForceModel().rule if rule is None else rule  # the push the statics (F_H) assume
        if rule not in PUSH_RULES:
            raise ValueError(f"rule must be one of {PUSH_RULES}, got {rule!r}")
        self.support_bw, self.contact, self.rule = float(support_bw), contact, rule
        e = self.env
        self.hip_z0, self.hip_z1 = e.seated_and_standing_hip_height()

    def contact_offset(self) -> float:
        e = self.env
        if self.contact == "design":
            return float(e.design.c)
        from srl_gym.statics.sts import sts_braced_force

        cs = np.linspace(*e.contact_range, 21)
        X = np.tile(e.design.to_vector(), (len(cs), 1))
        X[:, 4] = cs
        f = sts_braced_force(X, e.structure, e.human, e.motion).force
        if not e.with_srl:
            return float(cs[int(np.argmax(f))])
        # the static metric's posture is not the seated start, and a rigidly fixed foot that runs out of reach
        # during the rise pulls the pelvis down: take the best c whose foot stays in reach over the whole rise
        # (`contact_reach`); with a foot that lifts off under tension (``brace_release_bw``) reaching it now is enough
        reach = e.contact_reaches(cs)
        ok = reach > 0.0 if e.brace_release_bw is not None else reach >= 1.0
        if ok.any():
            return float(cs[int(np.argmax(np.where(ok, f, -np.inf)))])
        if (reach == 0.0).any():  # no contact holds for the rise: an unreachable c leaves the SRL unbraced
            return float(cs[int(np.argmax(np.where(reach == 0.0, f, -np.inf)))])
        longest = reach == reach.max()  # every c is reachable now, none for the whole rise: the longest reach
        return float(cs[int(np.argmax(np.where(longest, f, -np.inf)))])

    def _profile(self) -> float:
        e = self.env
        t = e.k * e.dt
        ramp = np.clip((t - e.ref.seat_off_time + 0.3) / 0.3, 0.0, 1.0)
        rise = np.clip((e.hip_position()[1] - self.hip_z0) / (self.hip_z1 - self.hip_z0), 0.0, 1.0)
        return float(ramp * (1.0 - rise))

    def _act(self, obs: np.ndarray) -> np.ndarray:
        e = self.env
        a = np.zeros(3, dtype=np.float32)
        if e.contact_c is None:
            lo, hi = e.contact_range
            a[0] = 2.0 * (np.clip(self.contact_offset(), lo, hi) - lo) / (hi - lo) - 1.0
            return a
        if not e.braced:
            return a
        J = e.physics.foot_jacobian()  # (x, z) of the foot w.r.t. q2, q3
        peak = e.physics.srl.peak
        # the foot's push and its torque-limited force by the rule the statics use (srl_gym.statics.sts)
        from srl_gym.statics.sts import support_direction

        u, f_max = support_direction(J, peak, self.rule)
        F = min(self.support_bw * e.body_weight * self._profile(), float(f_max))
        a[1:3] = (J.T @ (F * u)) / peak
        return np.clip(a, -1.0, 1.0)


class GaitReplayAgent(ScriptedPolicy):
    """Gait replay for GaitFollow (Huo §IV-D: the SRL's joints follow an offline trajectory derived from the
    human's leg): PD on q2, q3 to the replay trajectory at the followed leg's estimated phase (+ the gait's
    offset) with gravity and Coriolis compensation, plus, while the target is in stance, a body-weight support
    push tau = -J^T (0, 0, F) with F = ``support_bw`` body weights x the stance load share of the target phase
    (``stance_load``). Gains: inertia-scaled PD of ``bandwidth_hz``; torques clipped to the motors' peaks by
    the action range."""

    def __init__(self, env, bandwidth_hz: float = 2.5, damping_ratio: float = 0.8, support_bw: float = 0.1,
                 lookahead_s: float = 0.0):
        super().__init__(env)
        e = self.env
        if not e.with_srl:
            raise ValueError("GaitReplayAgent needs the env with its SRL (with_srl=True)")
        require_action_mode(self, ("torque", "joint_pd"))
        self.w, self.zeta, self.support_bw = 2 * np.pi * bandwidth_hz, damping_ratio, float(support_bw)
        self.lookahead = float(lookahead_s) / e.ref.stride_time  # phase lead that offsets the PD's lag

    def _act(self, obs: np.ndarray) -> np.ndarray:
        from srl_gym.envs.gait_follow import stance_load

        e = self.env
        p = e.physics
        srl = p.srl
        tp = float(np.mod(e.target_phase() + self.lookahead, 1.0))
        q_ref, qd_ref = e.replay_q(tp)
        if e.action_mode == "joint_pd":
            return e.actuation.normalized_targets(q_ref).astype(np.float32)
        inertia = joint_inertia(e.model, e.data, srl.vadr)
        tau = inertia * (self.w**2 * (q_ref - srl.q) + 2 * self.zeta * self.w * (qd_ref - srl.qd)) + srl.bias
        load = float(stance_load(tp, e.ref.contact_on, e.ref.contact_off))
        if load > 0 and self.support_bw > 0:
            jac = p.point_jacobian(p.srl_foot(), p.srl_foot_body())
            tau -= jac[2, srl.vadr] * self.support_bw * load * e.body_weight
        return np.clip(tau / srl.peak, -1.0, 1.0).astype(np.float32)
