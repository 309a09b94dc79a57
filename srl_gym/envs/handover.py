"""Handover: the SRL grasps an object on the table and places it in the human's moving right hand (Huo §IV-C-2's
grasp protocol ends with the SRL handing each object to the subject).

`srl_gym.envs.grasp_reach.GraspReachEnv` with the ``handover`` scene (the same table, objects and SRL; the human's
right hand has a grip, `srl_gym.models.scene._add_hand_grip`). It is the physics of the ``handover`` task of
`srl_gym.multiagent.human_srl_v0`, where the human is an agent; it is not registered as a Gymnasium id of its own
(the single-agent view is ``srl_gym/HumanSRL-Handover-v0``). The human's grip and torques can be driven from
outside (``step(..., human_torque=, human_grip=)``).
"""

from __future__ import annotations

import numpy as np

from srl_gym.envs.base import check_number, sum_terms
from srl_gym.envs.grasp_reach import GraspReachEnv
from srl_gym.fastmath import clip, norm
from srl_gym.models.scene import TABLE_TOP_FRACTION


def smoothstep(x: float) -> float:
    """Quintic smoothstep on [0, 1] (zero velocity and acceleration at both ends)."""
    x = min(max(x, 0.0), 1.0)
    return x**3 * (10 - 15 * x + 6 * x**2)


class HandoverEnv(GraspReachEnv):
    """The SRL in upper-limb mode hands an object from the table to the standing human.

    The human's built-in controller (the base class's computed-torque PD) tracks a reference in which the right
    arm rises from hanging to a receiving posture (shoulder flexion ``receive_posture[0]``, elbow flexion
    ``receive_posture[1]`` [rad]: forearm and hand about horizontal, the hand ~1.1 m high and 0.45 m in front)
    over ``raise_time`` s, then sways (shoulder flexion +- ``sway_deg`` with period ``sway_period`` s): the SRL
    must hit a moving target. The built-in grip closes the hand (``human/hand_grip_r``, 30 N adhesion) while the
    object touches it. The SRL's action is GraspReach's (q1..q4 torques, gripper pressure).

    ## Observation (float64, 32; 37 with ``design_in_obs``)
    GraspReach's 24 (indices 0-23), then hand centre relative to the gripper tip (24-26) [m], object relative to
    the hand centre (27-29) [m], the human's grip command (30, 0..1), 1 if the object touches the hand (31); then
    the design (only with ``design_in_obs``).

    ## Reward (the SRL's task reward)
    Until the human holds the object: ``reward_reach`` = w_reach (1 - tanh(10 d_tip-object)), ``reward_grasp``
    = w_grasp x pressure while touching, ``reward_carry`` = w_carry (1 - tanh(5 d_object-hand)) while the gripper
    touches the object and it is above the table; ``reward_handover`` = w_handover while the object is in the hand
    (touching it, grip closed), ``reward_release`` = w_release while it is in the hand and the gripper no longer
    touches it; ``reward_ctrl`` = -w_ctrl ||tau / tau_peak||^2.

    ## Episode end
    Termination when the object falls (0.2 m below its start) or the physics diverges. ``info["is_success"]``
    latches True once the object has been in the hand, free of the gripper and above the table top, for
    ``hold_time`` s, after the SRL had lifted it off the table (a hand that sweeps an object off the table does
    not count; the built-in grip only closes on an object the SRL has picked up).

    ## Arguments
    GraspReach-v0's (`GraspReachEnv`, default ``placement="table_far"``), and:

    | argument | default | meaning |
    |---|---|---|
    | ``receive_posture`` | (0.4, 1.1) | shoulder flexion, elbow flexion of the receiving hand [rad] |
    | ``raise_time`` | 1.0 | time to raise the hand [s] |
    | ``sway_deg``, ``sway_period`` | 4, 4 | shoulder-flexion sway of the waiting hand [deg, s] |
    | ``hold_time`` | 0.5 | time in the hand, free of the gripper, for success [s] |
    | ``carry_weight``, ``handover_weight``, ``release_weight`` | 2, 3, 5 | reward weights |
    | ``carry_scale`` | 0.2 | object-hand distance scale of the carry term [m] |

    ## Version history
    - v0: initial version; the env-layer release kept the trajectories (the unassisted EMG reference changed: the
      standing human's legs carry the pelvis weld's load).
    """

    task = "handover"
    env_id = "srl_gym.envs.handover:HandoverEnv"

    def __init__(self, receive_posture: tuple[float, float] = (0.4, 1.1), raise_time: float = 1.0,
                 sway_deg: float = 4.0, sway_period: float = 4.0, hold_time: float = 0.5, carry_weight: float = 2.0,
                 handover_weight: float = 3.0, release_weight: float = 5.0, placement: str = "table_far",
                 carry_scale: float = 0.2, **kwargs):
        sf, ef = receive_posture
        if not (0.0 <= sf <= 1.2 and 0.3 <= ef <= 1.8):
            raise ValueError(f"{self.env_id}: receive_posture (shoulder flexion, elbow flexion) must lie in "
                             f"[0, 1.2] x [0.3, 1.8] rad, got {receive_posture!r}")
        if not (0.0 < raise_time <= 5.0):
            raise ValueError(f"{self.env_id}: raise_time must be in (0, 5] s, got {raise_time!r}")
        if not (0.0 <= sway_deg <= 20.0) or not (0.5 <= sway_period <= 20.0):
            raise ValueError(f"{self.env_id}: sway_deg must be in [0, 20] and sway_period in [0.5, 20] s, "
                             f"got {sway_deg!r}, {sway_period!r}")
        self.receive_posture = (float(sf), float(ef))
        self.raise_time, self.sway, self.sway_period = float(raise_time), np.deg2rad(sway_deg), float(sway_period)
        self.w_handover = {k: check_number(self.env_id, f"{k}_weight", v, 0.0, 1e6)
                           for k, v in (("carry", carry_weight), ("handover", handover_weight),
                                        ("release", release_weight))}
        self.carry_scale = check_number(self.env_id, "carry_scale", carry_scale, 0.0, 10.0, low_open=True)
        self._grip = 0.0
        super().__init__(placement=placement, hold_time=hold_time, **kwargs)

    def _obs_size(self) -> int:
        return 32 + (5 if self.design_in_obs else 0)

    # ------------------------------------------------------------------------------ setup
    def _build(self, design) -> None:
        super()._build(design)
        m = self.model
        self._hand_geom = m.geom("human/hand_r_geom").id
        self._hand_grip_act = m.actuator("human/hand_grip_r").id
        self._sf_i = self.physics.human.names.index("human/shoulder_flex_r")
        self._ef_i = self.physics.human.names.index("human/elbow_flex_r")
        self._table_top = TABLE_TOP_FRACTION * self.human.height

    def _reset_extra(self) -> None:
        self._grip = 0.0
        self._picked = False  # the SRL has lifted the object off the table (latched)
        self._human_ref = self.hand_reference(0.0)

    def hand_reference(self, t: float) -> np.ndarray:
        """The human's reference posture at time ``t`` [s]: standing, the right arm raised to the receiving
        posture over ``raise_time`` and then swaying in shoulder flexion."""
        ref = self._human_ref0.copy()
        s = smoothstep(t / self.raise_time)
        sf, ef = self.receive_posture
        sway = self.sway * np.sin(2 * np.pi * max(t - self.raise_time, 0.0) / self.sway_period)
        ref[self._sf_i] += s * sf + sway
        ref[self._ef_i] += s * ef
        return ref

    # ------------------------------------------------------------------------------ geometry
    def object_touches_hand(self) -> bool:
        return self.physics.in_contact(self._hand_geom, self.physics.obj_geom[self.target])

    def hand_position(self) -> np.ndarray:
        """Centre of the right hand's geom [m] (world)."""
        return self.data.geom_xpos[self._hand_geom].copy()

    def hand_top(self) -> np.ndarray:
        """Top of the (about horizontal) hand capsule: where an object is put down [m]."""
        return self.hand_position() + np.array([0.0, 0.0, self.model.geom_size[self._hand_geom][0]])

    def object_in_hand(self) -> bool:
        return self.object_touches_hand() and self._grip > 0.5

    def grip_rule(self) -> float:
        """The built-in human's grip: closed (1) while the object touches the hand after the SRL has picked it up
        (the human waits for the handover), else open (0)."""
        return 1.0 if self._picked and self.object_touches_hand() else 0.0

    @property
    def grip(self) -> float:
        """The human's grip command of this step (0 open .. 1 closed)."""
        return float(self._grip)

    @property
    def time(self) -> float:
        """Seconds since the episode start."""
        return float(self._t)

    # ------------------------------------------------------------------------------ step parts
    def step(self, action, human_torque: np.ndarray | None = None, human_grip: float | None = None):
        """As `GraspReachEnv.step`; ``human_grip`` in [0, 1] replaces the built-in grip rule for this step."""
        return super().step(action, human_torque=human_torque, human_grip=human_grip)

    def _control(self, a: np.ndarray, human_torque: np.ndarray | None = None, human_grip: float | None = None) -> None:
        self._grip = self.grip_rule() if human_grip is None else float(clip(human_grip, 0.0, 1.0))
        super()._control(a, human_torque)
        self.data.ctrl[self._hand_grip_act] = self._grip
        lumbar = self._human_ref[self._lumbar_i]  # GraspReach's optional torso sway
        self._human_ref = self.hand_reference(self._t)
        self._human_ref[self._lumbar_i] = lumbar

    def _get_obs(self) -> np.ndarray:
        base = super()._get_obs()
        design = base[24:]
        d, p = self.data, self.physics
        hand = self.hand_position()
        extra = [hand - d.site_xpos[p.ee_site], d.xpos[p.obj_body[self.target]] - hand, [self._grip],
                 [float(self.object_touches_hand())]]
        return np.concatenate([base[:24], *extra, design]).astype(np.float64)

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        d = self.data
        obj = d.xpos[self.physics.obj_body[self.target]]
        touch = self.touching()
        lifted = bool(obj[2] > self.start_height + 0.5 * self.lift_height)
        in_hand = self.object_in_hand()
        free = in_hand and not touch
        self._picked = self._picked or (touch and lifted)
        if free and self._picked and obj[2] > self._table_top:
            self._held += self.dt
        else:
            self._held = 0.0
        if self._held >= self.hold_time - 1e-9:
            self._success = True
        before = 0.0 if in_hand else 1.0
        dist = norm(self.tip_to_object())
        d_hand = norm(obj - self.hand_position())
        w, wh = self.w, self.w_handover
        terms = {
            "reward_reach": before * w["reach"] * (1.0 - float(np.tanh(dist / self.reach_scale))),
            "reward_grasp": before * w["grasp"] * self._pressure * float(touch),
            "reward_carry": wh["carry"] * (1.0 - float(np.tanh(d_hand / self.carry_scale))) * float(touch and lifted),
            "reward_handover": wh["handover"] * float(in_hand),
            "reward_release": wh["release"] * float(free),
            "reward_ctrl": -w["ctrl"] * float(np.sum(np.square(self.actuation.torque_fraction()))),
        }
        total = sum_terms(terms)
        return total, terms

    def episode_metrics(self, infos: list[dict]) -> dict:
        """GraspReach's metrics with the handover's distance: the object to the receiving hand at the episode's end
        and on average (``object_to_hand_final``, ``_mean`` [m]) instead of the SRL gripper to the object (which
        grows once the SRL lets go)."""
        out = super().episode_metrics(infos)
        for k in ("distance_final", "distance_mean"):
            out.pop(k, None)
        d = [i["object_to_hand"] for i in infos if "object_to_hand" in i]
        if d:
            out["object_to_hand_final"], out["object_to_hand_mean"] = float(d[-1]), float(np.mean(d))
        return out

    def _get_info(self) -> dict:
        info = super()._get_info()
        if not info:
            return info
        info.pop("placement", None)
        return {**info, "in_hand": self.object_in_hand(), "hand_grip": float(self._grip),
                "object_to_hand": float(np.linalg.norm(self.data.xpos[self.physics.obj_body[self.target]]
                                                       - self.hand_position()))}
