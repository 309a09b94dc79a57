"""Scene builder: floor, lights, cameras, task props, the human and the SRL, compiled in memory."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

import mujoco
import numpy as np

from srl_gym.design import SRLDesign
from srl_gym.errors import InvalidDesignError
from srl_gym.human import Human, HumanConfig, make_human
from srl_gym.models._spec import GEOM, WORLD_CONAFFINITY, WORLD_CONTYPE, add_room, add_visual_geom, new_spec
from srl_gym.models.human_model import RootType, _limb_radius, add_human
from srl_gym.models.srl_model import add_srl
from srl_gym.robot import Mode, SRLStructure, srl_total_mass

Task = Literal["grasp_reach", "gait_follow", "sit_to_stand", "handover"]


@dataclass(frozen=True)
class TaskSpec:
    """What a task puts in the scene: SRL mode, human root joint and props."""

    mode: Mode
    root: RootType
    description: str


TASKS: MappingProxyType[str, TaskSpec] = MappingProxyType(
    {
        "grasp_reach": TaskSpec("upper", "fixed", "standing human, SRL in upper-limb mode, a table in front"),
        "gait_follow": TaskSpec("lower", "free", "human on a treadmill deck, SRL in lower-limb mode"),
        "sit_to_stand": TaskSpec("lower", "free", "human seated on a chair, SRL in lower-limb mode"),
        "handover": TaskSpec("upper", "fixed", "grasp_reach's table and objects; the human's right hand can grip"),
    }
)
CAMERAS = ("side", "front", "top", "track")
#: Objects of the grasping task (Huo §IV-B/C-2 used a wide cup and an orange among ten objects):
#: name -> (geom type, size, mass [kg], rgba). Sizes are geom half-sizes / radii [m].
GRASP_OBJECTS = {
    "cup": ("cylinder", (0.045, 0.05), 0.15, (0.95, 0.95, 0.98, 1.0)),
    "orange": ("sphere", (0.04,), 0.18, (1.0, 0.55, 0.05, 1.0)),
    "box": ("box", (0.03, 0.03, 0.03), 0.10, (0.2, 0.5, 0.9, 1.0)),
    "bottle": ("cylinder", (0.035, 0.06), 0.30, (0.1, 0.7, 0.3, 1.0)),
}
#: Table and low shelf (cabinet) of the grasping task: top heights as fractions of body height H.
TABLE_TOP_FRACTION = 0.45
SHELF_TOP_FRACTION = 0.30
TIMESTEP = 0.002
#: Grip of the human's right hand in the handover task: adhesion at full closure [N] (assumption: enough for the
#: 0.1-0.3 kg objects with a wide margin, far below a healthy power grip of ~400 N) and the distance from which
#: the closing fingers take hold [m] (the SRL gripper's value).
HAND_GRIP_N = 30.0
HAND_GRIP_REACH_M = 0.01


@dataclass(frozen=True)
class Scene:
    """A compiled scene and what it was built from."""

    model: mujoco.MjModel
    design: SRLDesign
    human: Human
    structure: SRLStructure
    task: str
    mode: Mode
    init_qpos: np.ndarray = field(repr=False)
    srl_mass: float = 0.0

    def summary(self) -> dict:
        """Counts and masses a user wants to see (``make demo`` prints this)."""
        m = self.model
        srl_bodies = [i for i in range(m.nbody) if m.body(i).name.startswith("srl/")]
        human_bodies = [i for i in range(m.nbody) if m.body(i).name.startswith("human/")]
        return {
            "task": self.task,
            "srl_mode": self.mode,
            "design": self.design.as_dict(),
            "bodies": int(m.nbody),
            "joints": int(m.njnt),
            "dofs": int(m.nv),
            "actuators": int(m.nu),
            "srl_actuators": [m.actuator(i).name for i in range(m.nu) if m.actuator(i).name.startswith("srl/")],
            "human_actuators": sum(m.actuator(i).name.startswith("human/") for i in range(m.nu)),
            "cameras": [m.camera(i).name for i in range(m.ncam)],
            "srl_mass_kg": float(sum(m.body_mass[i] for i in srl_bodies)),
            "human_mass_kg": float(sum(m.body_mass[i] for i in human_bodies)),
            "model_hash": model_hash(m),
        }


def model_hash(model: mujoco.MjModel) -> str:
    """Short content hash of a compiled model (provenance for studies)."""
    h = hashlib.sha256()
    for arr in (model.body_mass, model.body_pos, model.body_inertia, model.jnt_axis, model.jnt_range,
                model.actuator_ctrlrange, model.geom_size, model.site_pos):
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()[:16]


def build_scene(
    design: SRLDesign | str | np.ndarray | list | None = None,
    human: Human | HumanConfig | str | None = None,
    task: Task = "grasp_reach",
    *,
    root: RootType | None = None,
    structure: SRLStructure | str = "srl_huo2025",
) -> mujoco.MjModel:
    """Compiled ``MjModel`` of the human wearing the SRL for ``task`` (see :func:`make_scene`)."""
    return make_scene(design, human, task, root=root, structure=structure).model


def make_scene(
    design: SRLDesign | str | np.ndarray | list | None = None,
    human: Human | HumanConfig | str | None = None,
    task: Task = "grasp_reach",
    *,
    root: RootType | None = None,
    structure: SRLStructure | str = "srl_huo2025",
    with_srl: bool = True,
) -> Scene:
    """Build the scene in memory with ``mujoco.MjSpec`` and compile it.

    ``design``: :class:`SRLDesign`, preset name or 5-vector (default ``huo2025_optimal``);
    ``human``: :class:`Human`, :class:`HumanConfig` or config name (default ``healthy_male``);
    ``task``: one of :data:`TASKS` (sets the SRL mode, the human's root joint and the props);
    ``root``: override the human's root joint (``"free"`` or ``"fixed"``); ``with_srl=False`` builds
    the same scene without the SRL (the unassisted reference of the EMG proxy).
    A compile failure raises :class:`InvalidDesignError` naming the link.
    """
    design = SRLDesign.coerce(design)
    hum = make_human(human)
    struct = structure if isinstance(structure, SRLStructure) else SRLStructure.load(structure)
    if task not in TASKS:
        import difflib

        hint = difflib.get_close_matches(str(task), list(TASKS), n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ValueError(f"unknown task {task!r}{extra} (available: {', '.join(TASKS)})")
    tspec = TASKS[task]
    root = root or tspec.root

    spec = new_spec(f"srl_gym_{task}", TIMESTEP)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960

    ground_z = _add_world(spec, task, hum)
    seated = task == "sit_to_stand"
    pelvis_pos = np.array([0.0, 0.0, ground_z + hum.pelvis_height])
    pelvis = add_human(spec, spec.worldbody, hum, pelvis_pos, root=root)
    if task == "handover":
        _add_hand_grip(spec)
    if with_srl:
        add_srl(spec, pelvis, design, struct, hum, tspec.mode)
    _add_cameras(spec, pelvis, hum)

    try:
        model = spec.compile()
    except ValueError as exc:  # mujoco reports compile errors as ValueError
        raise InvalidDesignError(f"design {design} does not compile for task {task!r}: {exc}") from exc
    init_qpos = _initial_qpos(model, hum, struct, design, seated, ground_z, with_srl)
    spec.add_key(name="init", qpos=init_qpos)
    model = spec.compile()
    mass = srl_total_mass(struct, design, tspec.mode) if with_srl else 0.0
    return Scene(model, design, hum, struct, task, tspec.mode, init_qpos, mass)


def make_human_scene(human: Human | HumanConfig | str | None, task: Task = "grasp_reach") -> mujoco.MjModel:
    """The task's scene with the human alone (no SRL)."""
    return make_scene(None, human, task, with_srl=False).model


def _add_world(spec: mujoco.MjSpec, task: str, human: Human) -> float:
    """Floor, lights and the task's props; returns the height of the surface the human stands on."""
    wb = spec.worldbody
    deck = 0.0
    if task == "gait_follow":
        deck = 0.10  # treadmill deck top above the room floor
    add_room(spec, (6.0, 6.0), WORLD_CONTYPE, WORLD_CONAFFINITY)
    ct, ca = WORLD_CONTYPE, WORLD_CONAFFINITY
    H = human.height
    if task in ("grasp_reach", "handover"):
        top = TABLE_TOP_FRACTION * H  # table top at 0.79 m for 1.75 m
        add_visual_geom(wb, "table", ct, ca, type=GEOM.mjGEOM_BOX, pos=[0.55, -0.25, top - 0.02],
                        size=[0.25, 0.40, 0.02], rgba=[0.55, 0.40, 0.25, 1.0])
        add_visual_geom(wb, "table_leg", ct, ca, type=GEOM.mjGEOM_BOX, pos=[0.55, -0.25, 0.5 * (top - 0.04)],
                        size=[0.04, 0.04, 0.5 * (top - 0.04)], rgba=[0.45, 0.32, 0.2, 1.0])
        shelf = SHELF_TOP_FRACTION * H  # a low cabinet to the front right, below the standing hand's reach
        add_visual_geom(wb, "shelf", ct, ca, type=GEOM.mjGEOM_BOX, pos=[0.5, -0.87, 0.5 * shelf],
                        size=[0.17, 0.13, 0.5 * shelf], rgba=[0.6, 0.6, 0.62, 1.0])
        _add_grasp_objects(spec)
    elif task == "gait_follow":
        add_visual_geom(wb, "treadmill_deck", ct, ca, type=GEOM.mjGEOM_BOX, pos=[0, 0, 0.5 * deck],
                        size=[0.9, 0.45, 0.5 * deck], rgba=[0.15, 0.15, 0.15, 1.0], friction=[1.0, 0.005, 0.0001])
    elif task == "sit_to_stand":
        seat = _seat_height(human)
        add_visual_geom(wb, "chair_seat", ct, ca, type=GEOM.mjGEOM_BOX, pos=[-0.05, 0, seat - 0.02],
                        size=[0.22, 0.25, 0.02], rgba=[0.35, 0.25, 0.2, 1.0])
        add_visual_geom(wb, "chair_base", ct, ca, type=GEOM.mjGEOM_BOX, pos=[-0.05, 0, 0.5 * (seat - 0.04)],
                        size=[0.18, 0.2, 0.5 * (seat - 0.04)], rgba=[0.3, 0.22, 0.18, 1.0])
    return deck


def _add_hand_grip(spec: mujoco.MjSpec) -> None:
    """Actuator ``human/hand_grip_r``: adhesion (0 = open, 1 = closed) on the contacts of the right hand's geom,
    which takes hold from :data:`HAND_GRIP_REACH_M` away (as the SRL's soft gripper)."""
    g = spec.geom("human/hand_r_geom")
    g.margin = HAND_GRIP_REACH_M
    g.gap = HAND_GRIP_REACH_M
    g.condim = 4
    act = spec.add_actuator(name="human/hand_grip_r", target="human/hand_r", trntype=mujoco.mjtTrn.mjTRN_BODY)
    act.set_to_adhesion(HAND_GRIP_N)
    act.ctrlrange = [0.0, 1.0]
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def grasp_object_park(i: int) -> np.ndarray:
    """Resting place on the floor, far from everything, of grasp object ``i`` when it is not in use."""
    return np.array([-1.5, 1.0 + 0.3 * i, 0.1])


def _add_grasp_objects(spec: mujoco.MjSpec) -> None:
    """Free bodies ``object/<name>`` (contact with the world, the SRL, the human and each other)."""
    types = {"cylinder": GEOM.mjGEOM_CYLINDER, "sphere": GEOM.mjGEOM_SPHERE, "box": GEOM.mjGEOM_BOX,
             "capsule": GEOM.mjGEOM_CAPSULE}
    for i, (name, (kind, size, mass, rgba)) in enumerate(GRASP_OBJECTS.items()):
        b = spec.worldbody.add_body(name=f"object/{name}", pos=grasp_object_park(i))
        b.add_freejoint(name=f"object/{name}_free")
        size3 = list(size) + [0.0] * (3 - len(size))
        g = b.add_geom(name=f"object/{name}_geom", type=types[kind], size=size3, rgba=list(rgba), mass=mass,
                       friction=[1.0, 0.01, 0.001], condim=4)
        g.contype = WORLD_CONTYPE
        g.conaffinity = WORLD_CONAFFINITY
        b.add_site(name=f"object/{name}_site", pos=[0, 0, 0], size=[0.01, 0, 0], rgba=[1, 1, 0, 0.5], group=3)


def _seat_height(human: Human) -> float:
    """Chair seat top: knee level minus the thigh's drawn radius, so thighs rest on it at 90 deg."""
    thigh = human.segments["thigh_r"]
    knee_level = human.pelvis_height - thigh.length
    return knee_level - _limb_radius(thigh.mass, thigh.length)


def _add_cameras(spec: mujoco.MjSpec, pelvis: mujoco.MjsBody, human: Human) -> None:
    z = 0.55 * human.height
    wb = spec.worldbody
    wb.add_camera(name="side", pos=[0.35, -3.2, z], xyaxes=[1, 0, 0, 0, 0, 1], fovy=45)
    wb.add_camera(name="front", pos=[3.2, -0.15, z], xyaxes=[0, 1, 0, 0, 0, 1], fovy=45)
    wb.add_camera(name="top", pos=[0.2, 0.0, 3.8], xyaxes=[1, 0, 0, 0, 1, 0], fovy=45)
    pelvis.add_camera(name="track", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, pos=[1.9, -2.3, 0.4],
                      xyaxes=[0.77, 0.64, 0, -0.12, 0.14, 0.98], fovy=50)


def _initial_qpos(
    model: mujoco.MjModel, human: Human, structure: SRLStructure, design: SRLDesign, seated: bool, ground_z: float,
    with_srl: bool = True,
) -> np.ndarray:
    """Standing posture, SRL at its zero configuration; for sit-to-stand the human sits on the chair
    (hips and knees at 90 deg) and the SRL's foot rests on the floor c in front of the human's feet."""
    from srl_gym.kinematics import srl_lower_ik

    qpos = model.qpos0.copy()
    if not seated:
        return qpos
    thigh = human.segments["thigh_r"]
    hip_z = _seat_height(human) + _limb_radius(thigh.mass, thigh.length)
    if model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and model.joint(0).name == "human/root":
        qpos[2] = hip_z
    seated = {"hip_flex": np.pi / 2, "knee_flex": np.pi / 2, "shoulder_flex": 0.35, "elbow_flex": 1.2}
    for side in ("r", "l"):
        for joint, angle in seated.items():  # hands rest above the thighs
            qpos[model.joint(f"human/{joint}_{side}").qposadr[0]] = angle
    if not with_srl:
        return qpos
    # Feet are now a thigh length in front of the hips; the SRL contact is c further forward.
    foot_x = thigh.length
    ee = structure.end_effectors[structure.mode("lower").end_effector]
    mount = structure.mount_position(human)
    target = np.array([foot_x + design.c, mount[1], -(hip_z - ground_z) + ee.contact_offset])
    q = srl_lower_ik(design, structure, human, target)[0]
    if np.all(np.isfinite(q)):
        for name, v in zip(("q2", "q3"), q):
            qpos[model.joint("srl/" + name).qposadr[0]] = v
    return qpos
