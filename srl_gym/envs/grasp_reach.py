"""``srl_gym/GraspReach-v0``: the waist-mounted SRL grasps an object the standing human cannot reach."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from srl_gym.envs.base import SRLBaseEnv, sum_terms
from srl_gym.models.scene import GRASP_OBJECTS, SHELF_TOP_FRACTION, TABLE_TOP_FRACTION, grasp_object_park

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


def object_half_height(name: str) -> float:
    """Height of an upright object's centre above the surface it stands on [m]."""
    kind, size, _, _ = GRASP_OBJECTS[name]
    if kind in ("cylinder", "box"):
        return float(size[-1])
    if kind == "sphere":
        return float(size[0])
    return float(size[0] + size[1])  # capsule: radius + half-length


class GraspReachEnv(SRLBaseEnv):
    """The SRL of Huo et al. (2025) in upper-limb mode grasps and lifts an object (Huo §IV-B/C-2).

    A standing human (pelvis fixed, as the paper's subjects keep their lower body still; optional trunk
    sway) wears the SRL on the right. Each episode puts one object — a wide cup, an orange, a box or a
    bottle — at a random place on the table or the shelf, mostly beyond the human's own reach. The
    pneumatic soft gripper is an adhesion actuator on the gripper body: it only holds what it touches.

    ## Action space
    ``Box(-1, 1, (5,))``: torques of q1..q4 as fractions of each motor's peak torque (108 / 108 / 24.8 /
    24.8 N m), and the gripper pressure (-1 = vented, 1 = full; 30 N adhesion at full pressure).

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
    ``reward_reach`` = w_reach (1 - tanh(10 d)) with d the tip-object distance; ``reward_grasp`` = w_grasp x
    pressure while touching; ``reward_lift`` = w_lift x min(lift / lift_height, 1) while touching;
    ``reward_ctrl`` = -w_ctrl ||tau / tau_peak||^2. The reward is their sum; every term is in ``info``.

    ## Episode end
    Truncation at the registered limit (200 steps = 4 s with ``frame_skip=10``). Termination when the
    object falls off (below the table by 0.2 m) or the physics diverges. ``info["is_success"]`` becomes
    True once the object has been held ``lift_height`` above its start for ``hold_time`` seconds.
    """

    task = "grasp_reach"
    env_id = "srl_gym/GraspReach-v0"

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
        torso_sway_deg: float = 0.0,
        **kwargs,
    ):
        unknown = [o for o in objects if o not in GRASP_OBJECTS]
        if unknown or not objects:
            raise ValueError(
                f"{self.env_id}: objects must be a non-empty subset of {list(GRASP_OBJECTS)}, got {objects!r}"
            )
        if placement not in (*REGIONS, "any"):
            raise ValueError(f"{self.env_id}: placement must be one of {[*REGIONS, 'any']}, got {placement!r}")
        if lift_height <= 0 or hold_time < 0:
            raise ValueError(f"{self.env_id}: lift_height must be > 0 and hold_time >= 0")
        self.objects = tuple(objects)
        self.placement = placement
        self.lift_height, self.hold_time = float(lift_height), float(hold_time)
        self.w = {"reach": reach_weight, "grasp": grasp_weight, "lift": lift_weight, "ctrl": ctrl_cost_weight}
        self.torso_sway = np.deg2rad(torso_sway_deg)
        super().__init__(**kwargs)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)
        self.observation_space = self._observation_space(20 + len(GRASP_OBJECTS))

    # ------------------------------------------------------------------------------ setup
    def _setup_task(self) -> None:
        m = self.model
        self._obj_names = list(GRASP_OBJECTS)
        self._obj_body = {n: m.body(f"object/{n}").id for n in self._obj_names}
        self._obj_geom = {n: m.geom(f"object/{n}_geom").id for n in self._obj_names}
        self._obj_qadr = {n: m.joint(f"object/{n}_free").qposadr[0] for n in self._obj_names}
        self._obj_vadr = {n: m.joint(f"object/{n}_free").dofadr[0] for n in self._obj_names}
        self._grip_act = m.actuator("srl/gripper_pressure").id
        self._grip_geom = m.geom("srl/gripper").id
        self._ee_site = m.site("srl/site_ee").id
        self._pivot = m.body("srl/base").id
        self._lumbar = m.joint("human/lumbar_flex").qposadr[0]
        self._lumbar_i = self._human_joints.index("human/lumbar_flex")
        self._human_ref0 = self._human_ref.copy()

    def _reset_task(self) -> None:
        rng = self.np_random
        self.target = self.objects[int(rng.integers(len(self.objects)))]
        for i, n in enumerate(self._obj_names):
            a = self._obj_qadr[n]
            self.data.qpos[a : a + 3] = grasp_object_park(i)
            self.data.qpos[a + 3 : a + 7] = [1, 0, 0, 0]
        region = self.placement if self.placement != "any" else ("table", "shelf")[int(rng.integers(2))]
        (x0, x1), (y0, y1) = REGIONS[region]
        top = (TABLE_TOP_FRACTION if region.startswith("table") else SHELF_TOP_FRACTION) * self.human.height
        half_h = object_half_height(self.target)
        pos = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), top + half_h + 0.002])
        a = self._obj_qadr[self.target]
        self.data.qpos[a : a + 3] = pos
        yaw = rng.uniform(-np.pi, np.pi)
        self.data.qpos[a + 3 : a + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        # ready posture (limb straight ahead at waist height, above the table and its objects) plus small
        # joint noise, as Gymnasium's MuJoCo envs do
        self.data.qpos[self._srl_qadr] = READY_POSTURE + rng.uniform(-0.02, 0.02, len(self._srl_qadr))
        self.start_height = pos[2]
        self.region = region
        self._pressure = 0.0
        self._held = 0.0
        self._success = False
        self._t = 0.0

    # ------------------------------------------------------------------------------ step parts
    def _apply_action(self, a: np.ndarray) -> None:
        self.data.ctrl[self._srl_act] = self._srl_torques(a[:4])
        self._pressure = float(0.5 * (np.clip(a[4], -1.0, 1.0) + 1.0))
        self.data.ctrl[self._grip_act] = self._pressure
        self._t += self.dt
        if self.torso_sway:
            self._human_ref[self._lumbar_i] = self._human_ref0[self._lumbar_i] + self.torso_sway * np.sin(
                2 * np.pi * self._t / 4.0)

    def _touching(self) -> bool:
        """True if a contact (within the gripper's 1 cm reach) pairs the gripper with the object."""
        d = self.data
        if d.ncon == 0:
            return False
        pairs = d.contact.geom[: d.ncon]
        g, o = self._grip_geom, self._obj_geom[self.target]
        return bool(np.any(((pairs[:, 0] == g) & (pairs[:, 1] == o)) | ((pairs[:, 0] == o) & (pairs[:, 1] == g))))

    def tip_to_object(self) -> np.ndarray:
        """Object centre minus gripper tip [m] (world axes)."""
        return self.data.xpos[self._obj_body[self.target]] - self.data.site_xpos[self._ee_site]

    def _get_obs(self) -> np.ndarray:
        d = self.data
        obj = self._obj_body[self.target]
        va = self._obj_vadr[self.target]
        onehot = np.zeros(len(self._obj_names))
        onehot[self._obj_names.index(self.target)] = 1.0
        parts = [
            d.qpos[self._srl_qadr], d.qvel[self._srl_vadr],
            d.site_xpos[self._ee_site] - d.xpos[self._pivot], self.tip_to_object(), d.qvel[va : va + 3],
            [d.xpos[obj][2] - self.start_height], [self._pressure], [float(self._touching())], onehot,
        ]
        if self.design_in_obs:
            parts.append(self._design_obs())
        return np.concatenate(parts).astype(np.float64)

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        dist = float(np.linalg.norm(self.tip_to_object()))
        touch = self._touching()
        lift = float(self.data.xpos[self._obj_body[self.target]][2] - self.start_height)
        if touch and lift >= self.lift_height:
            self._held += self.dt
        else:
            self._held = 0.0
        if self._held >= self.hold_time:
            self._success = True
        terms = {
            "reward_reach": self.w["reach"] * (1.0 - float(np.tanh(10.0 * dist))),
            "reward_grasp": self.w["grasp"] * self._pressure * float(touch),
            "reward_lift": self.w["lift"] * min(max(lift, 0.0) / self.lift_height, 1.0) * float(touch),
            "reward_ctrl": -self.w["ctrl"] * float(np.sum(np.square(np.clip(a[:4], -1, 1)))),
        }
        total = sum_terms(terms)
        return total, terms

    def _terminated(self) -> bool:
        return bool(self.data.xpos[self._obj_body[self.target]][2] < self.start_height - 0.2)

    def _task_info(self) -> dict:
        if not hasattr(self, "target"):
            return {}
        return {"is_success": bool(self._success), "object": self.target, "placement": self.region,
                "distance": float(np.linalg.norm(self.tip_to_object())), "held_s": float(self._held)}
