"""Parametric human: anthropometry, joint ranges of motion and strength from height, mass and sex.

Numbers live in ``configs/human/*.yaml`` (Winter 2009 segment table, AAOS ranges of motion, MVC
torques); this module turns a :class:`HumanConfig` into a :class:`Human` body model used by the
kinematics, the statics and the MuJoCo builder alike.

Frames: x forward, y left, z up. The pelvis frame has its origin at the midpoint of the two hip-joint
centres; every segment frame has its origin at its proximal joint centre and, in the anatomical zero
posture (standing, arms hanging, palms forward), the same orientation as the pelvis frame.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Literal

import numpy as np

from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.errors import ConfigError

Side = Literal["right", "left"]
SIDES: tuple[Side, Side] = ("right", "left")
SIDE_SUFFIX = {"right": "_r", "left": "_l"}
SIDE_SIGN = {"right": -1.0, "left": 1.0}  # sign of y for the side


# ------------------------------------------------------------------------------ config schemas
@dataclass(frozen=True)
class Levels:
    shoulder: float
    hip: float
    knee: float
    ankle: float
    lumbar: float
    head_top: float


@dataclass(frozen=True)
class Widths:
    shoulder: float
    hip: float
    hip_joint_fraction: float
    foot: float
    trunk_depth: float


@dataclass(frozen=True)
class Lengths:
    upper_arm: float
    forearm: float
    hand: float
    thigh: float
    shank: float
    foot: float


@dataclass(frozen=True)
class SegmentParams:
    mass: float
    com: float
    rgyr_transverse: float
    rgyr_longitudinal: float


@dataclass(frozen=True)
class PelvisParams:
    mass: float
    com: float


@dataclass(frozen=True)
class TorsoParams:
    mass: float


@dataclass(frozen=True)
class Anthropometry:
    """Segment table as fractions of height and mass (``configs/human/anthropometry_*.yaml``)."""

    source: str
    levels: Levels
    widths: Widths
    lengths: Lengths
    foot_heel_fraction: float
    segments: MappingProxyType[str, SegmentParams]
    pelvis: PelvisParams
    torso: TorsoParams
    trunk_head_neck_com: float

    def __post_init__(self) -> None:
        required = {"upper_arm", "forearm", "hand", "thigh", "shank", "foot"}
        missing = required - set(self.segments)
        if missing:
            raise ConfigError(f"anthropometry table lacks segments {sorted(missing)}")
        total = self.pelvis.mass + self.torso.mass + 2 * sum(self.segments[s].mass for s in required)
        if abs(total - 1.0) > 1e-3:
            raise ConfigError(f"segment mass fractions sum to {total:.4f}, expected 1.0")


@dataclass(frozen=True)
class JointParams:
    segment: str
    axis: tuple[float, float, float]
    range_deg: tuple[float, float]
    mvc: tuple[float, float]

    def __post_init__(self) -> None:
        lo, hi = self.range_deg
        if not lo < hi:
            raise ConfigError(f"range_deg must be increasing, got {list(self.range_deg)}")
        if min(self.mvc) <= 0:
            raise ConfigError(f"mvc torques must be positive magnitudes, got {list(self.mvc)}")
        if np.linalg.norm(self.axis) < 1e-9:
            raise ConfigError(f"joint axis must be non-zero, got {list(self.axis)}")


@dataclass(frozen=True)
class PassiveParams:
    damping: float
    armature: float


@dataclass(frozen=True)
class JointTable:
    """Joint axes, ranges of motion and MVC torques (``configs/human/joints.yaml``)."""

    reference_mass: float
    female_strength_ratio: float
    joints: MappingProxyType[str, JointParams]
    passive: PassiveParams


#: Order of the joints of each chain; lumbar joints are midline, the others exist per side.
TRUNK_JOINTS = ("lumbar_flex", "lumbar_bend", "lumbar_rot")
ARM_JOINTS = ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow_flex", "wrist_flex")
LEG_JOINTS = ("hip_flex", "hip_abd", "knee_flex", "ankle_flex")

_BOUNDS = {"height": (1.40, 2.10), "mass": (40.0, 150.0), "strength": (0.0, 1.5)}


def _is_human_config(path: Path) -> bool:
    """A file of ``configs/human`` that describes a human (height, mass, ...), not one of the tables it uses."""
    try:
        data = load_yaml(path)
    except ConfigError:
        return False
    return isinstance(data, dict) and "height" in data and "mass" in data


@dataclass(frozen=True)
class HumanConfig:
    """Who wears the SRL. Defaults: 1.75 m, 70 kg, male, SRL on the right side, healthy strength.

    ``strength_impaired`` scales every MVC torque of the ``impaired_side`` (1.0 healthy, e.g. 0.4
    after stroke); ``strength_healthy`` scales the other side. Midline (lumbar) joints use the mean.
    """

    height: float = 1.75
    mass: float = 70.0
    sex: Literal["male", "female"] = "male"
    impaired_side: Side = "right"
    strength_impaired: float = 1.0
    strength_healthy: float = 1.0
    anthropometry: str = "anthropometry_winter2009"
    joints: str = "joints"

    def __post_init__(self) -> None:
        for name in ("height", "mass"):
            lo, hi = _BOUNDS[name]
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or not lo <= v <= hi:
                unit = "m" if name == "height" else "kg"
                raise ConfigError(f"human {name} = {v!r} {unit} is outside the supported range [{lo}, {hi}] {unit}")
        for name in ("strength_impaired", "strength_healthy"):
            lo, hi = _BOUNDS["strength"]
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or not lo < v <= hi:
                raise ConfigError(f"human {name} = {v!r} is outside the allowed range ({lo}, {hi}]")
        if self.impaired_side not in SIDES:
            raise ConfigError(f"human impaired_side = {self.impaired_side!r}; allowed: 'right', 'left'")
        if self.sex not in ("male", "female"):
            raise ConfigError(f"human sex = {self.sex!r}; allowed: 'male', 'female'")

    @classmethod
    def load(cls, name_or_path: str | os.PathLike = "healthy_male", **overrides) -> HumanConfig:
        """Load ``configs/human/<name>.yaml`` (or a path); keyword overrides replace its keys."""
        path = resolve_config_path(name_or_path, "human", listed=_is_human_config)
        data = {**load_yaml(path), **overrides}
        return from_mapping(cls, data, where=str(path))

    def strength(self, side: Side | None) -> float:
        """Strength factor of ``side`` (``None`` = midline joint: mean of both sides)."""
        if side is None:
            return 0.5 * (self.strength_impaired + self.strength_healthy)
        return self.strength_impaired if side == self.impaired_side else self.strength_healthy


# ------------------------------------------------------------------------------ derived model
@dataclass(frozen=True)
class Segment:
    """A rigid body segment: origin at its proximal joint, expressed in its parent's frame."""

    name: str
    parent: str | None
    pos: np.ndarray  # origin in the parent frame [m]
    length: float  # [m]
    mass: float  # [kg]
    com: np.ndarray  # centre of mass in the segment frame [m]
    inertia: np.ndarray  # principal moments about the CoM along the segment axes [kg m^2]
    side: Side | None = None


@dataclass(frozen=True)
class HumanJoint:
    """A torque-driven hinge. ``torque_limits`` = (negative, positive) direction capacity [N m]."""

    name: str
    segment: str
    axis: np.ndarray  # unit axis in the segment (= parent, at zero) frame
    range: np.ndarray  # (lower, upper) [rad]
    mvc: np.ndarray  # healthy (negative, positive) MVC torque magnitudes [N m] for this body
    torque_limits: np.ndarray  # mvc x strength factor of the side [N m]
    side: Side | None = None


@dataclass(frozen=True)
class Human:
    """Body model of one person (segments, joints, landmarks), built from a :class:`HumanConfig`."""

    config: HumanConfig
    segments: MappingProxyType[str, Segment]
    joints: MappingProxyType[str, HumanJoint]
    landmarks: MappingProxyType[str, np.ndarray] = field(repr=False)  # points in the pelvis frame
    pelvis_height: float  # height of the pelvis origin above the floor when standing [m]
    dims: MappingProxyType[str, float] = field(repr=False)  # body widths/depths [m]
    passive: PassiveParams = field(repr=False)
    source: str = ""

    @property
    def height(self) -> float:
        return self.config.height

    @property
    def mass(self) -> float:
        return self.config.mass

    @property
    def total_segment_mass(self) -> float:
        return float(sum(s.mass for s in self.segments.values()))

    def segment_origin(self, name: str) -> np.ndarray:
        """Origin of segment ``name`` in the pelvis frame at the zero posture."""
        p = np.zeros(3)
        seg = self.segments[name]
        while seg.parent is not None:
            p = p + seg.pos
            seg = self.segments[seg.parent]
        return p

    def chain_joints(self, chain: Literal["arm", "leg", "trunk"], side: Side | None = None) -> tuple[str, ...]:
        """Names of the joints of a chain, proximal to distal."""
        if chain == "trunk":
            return TRUNK_JOINTS
        if side not in SIDES:
            raise ValueError(f"side must be 'right' or 'left' for the {chain} chain, got {side!r}")
        base = ARM_JOINTS if chain == "arm" else LEG_JOINTS
        return tuple(j + SIDE_SUFFIX[side] for j in base)


def _box_inertia(mass: float, dx: float, dy: float, dz: float) -> np.ndarray:
    return mass / 12.0 * np.array([dy**2 + dz**2, dx**2 + dz**2, dx**2 + dy**2])


def mirror_axis(axis: np.ndarray, side: Side) -> np.ndarray:
    """Axis for ``side`` from the right-side axis: reflection in the sagittal plane (pseudo-vector)."""
    a = np.asarray(axis, dtype=float)
    return a.copy() if side == "right" else np.array([-a[0], a[1], -a[2]])


def build_human(config: HumanConfig | None = None) -> Human:
    """Derive segment lengths, masses, CoMs, inertias, joints and strength limits (Winter 2009)."""
    cfg = config or HumanConfig()
    table = from_mapping(
        Anthropometry, load_yaml(resolve_config_path(cfg.anthropometry, "human")), where=cfg.anthropometry
    )
    jtab = from_mapping(JointTable, load_yaml(resolve_config_path(cfg.joints, "human")), where=cfg.joints)
    H, M = cfg.height, cfg.mass
    lv, wd, ln = table.levels, table.widths, table.lengths
    hip_z = lv.hip * H
    segs: dict[str, Segment] = {}

    # Pelvis (root): Winter pelvis segment from L4/L5 down to the greater trochanter.
    pelvis_len = (lv.lumbar - lv.hip) * H
    m_pelvis = table.pelvis.mass * M
    pelvis_com = np.array([0.0, 0.0, pelvis_len * (1.0 - table.pelvis.com)])
    segs["pelvis"] = Segment(
        "pelvis", None, np.zeros(3), pelvis_len, m_pelvis, pelvis_com,
        _box_inertia(m_pelvis, wd.trunk_depth * H, wd.hip * H, pelvis_len),
    )
    # Torso (abdomen + thorax + head/neck), CoM set so pelvis+torso has Winter's THN CoM.
    m_torso = table.torso.mass * M
    z_thn = (lv.hip + table.trunk_head_neck_com * (lv.shoulder - lv.hip)) * H
    z_pelvis_com = hip_z + pelvis_com[2]
    z_torso_com = ((m_pelvis + m_torso) * z_thn - m_pelvis * z_pelvis_com) / m_torso
    torso_len = (lv.head_top - lv.lumbar) * H
    segs["torso"] = Segment(
        "torso", "pelvis", np.array([0.0, 0.0, pelvis_len]), torso_len, m_torso,
        np.array([0.0, 0.0, z_torso_com - lv.lumbar * H]),
        _box_inertia(m_torso, wd.trunk_depth * H, wd.shoulder * H, torso_len),
    )

    def limb(name: str, parent: str, pos: np.ndarray, side: Side, length: float) -> None:
        p = table.segments[name]
        m = p.mass * M
        it, il = m * (p.rgyr_transverse * length) ** 2, m * (p.rgyr_longitudinal * length) ** 2
        if name == "foot":
            heel = table.foot_heel_fraction * length
            com = np.array([p.com * length - heel, 0.0, -0.5 * lv.ankle * H])
            inertia = np.array([il, it, it])  # long axis = x
        else:
            com = np.array([0.0, 0.0, -p.com * length])
            inertia = np.array([it, it, il])  # long axis = z
        segs[name + SIDE_SUFFIX[side]] = Segment(name + SIDE_SUFFIX[side], parent, pos, length, m, com, inertia, side)

    for side in SIDES:
        s, y = SIDE_SUFFIX[side], SIDE_SIGN[side]
        shoulder = np.array([0.0, y * 0.5 * wd.shoulder * H, (lv.shoulder - lv.lumbar) * H])
        limb("upper_arm", "torso", shoulder, side, ln.upper_arm * H)
        limb("forearm", "upper_arm" + s, np.array([0.0, 0.0, -ln.upper_arm * H]), side, ln.forearm * H)
        limb("hand", "forearm" + s, np.array([0.0, 0.0, -ln.forearm * H]), side, ln.hand * H)
        hip = np.array([0.0, y * 0.5 * wd.hip_joint_fraction * wd.hip * H, 0.0])
        limb("thigh", "pelvis", hip, side, ln.thigh * H)
        limb("shank", "thigh" + s, np.array([0.0, 0.0, -ln.thigh * H]), side, ln.shank * H)
        limb("foot", "shank" + s, np.array([0.0, 0.0, -ln.shank * H]), side, ln.foot * H)

    # Joints with strength limits: MVC scaled by body mass and sex, times the side's strength factor.
    scale = (M / jtab.reference_mass) * (1.0 if cfg.sex == "male" else jtab.female_strength_ratio)
    joints: dict[str, HumanJoint] = {}
    for base, jp in jtab.joints.items():
        sides: tuple[Side | None, ...] = (None,) if jp.segment == "torso" else SIDES
        for side in sides:
            name = base if side is None else base + SIDE_SUFFIX[side]
            seg = jp.segment if side is None else jp.segment + SIDE_SUFFIX[side]
            if seg not in segs:
                raise ConfigError(f"{cfg.joints}: joint {base!r} refers to unknown segment {jp.segment!r}")
            axis = np.asarray(jp.axis, float) / np.linalg.norm(jp.axis)
            axis = axis if side is None else mirror_axis(axis, side)
            mvc = np.asarray(jp.mvc, float) * scale
            joints[name] = HumanJoint(
                name, seg, axis, np.deg2rad(np.asarray(jp.range_deg, float)), mvc, mvc * cfg.strength(side), side
            )

    dims = {
        "hip_width": wd.hip * H,
        "shoulder_width": wd.shoulder * H,
        "foot_width": wd.foot * H,
        "trunk_depth": wd.trunk_depth * H,
        "ankle_height": lv.ankle * H,
        "foot_heel": table.foot_heel_fraction * ln.foot * H,
    }
    hum = Human(
        cfg, MappingProxyType(segs), MappingProxyType(joints), MappingProxyType({}), hip_z,
        MappingProxyType(dims), jtab.passive, table.source,
    )
    marks = {}
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        marks["hip" + s] = hum.segment_origin("thigh" + s)
        marks["shoulder" + s] = hum.segment_origin("upper_arm" + s)
        # Grip point: the hand's centre of mass (Winter: 0.506 of the hand from the wrist).
        marks["hand" + s] = hum.segment_origin("hand" + s) + segs["hand" + s].com
        # Sole point under the ankle joint centre.
        marks["foot" + s] = hum.segment_origin("foot" + s) + np.array([0.0, 0.0, -lv.ankle * H])
        heel = table.foot_heel_fraction * ln.foot * H
        marks["toe" + s] = hum.segment_origin("foot" + s) + np.array([ln.foot * H - heel, 0.0, -lv.ankle * H])
        marks["heel" + s] = hum.segment_origin("foot" + s) + np.array([-heel, 0.0, -lv.ankle * H])
    marks["lumbar"] = hum.segment_origin("torso")
    marks["head_top"] = marks["lumbar"] + np.array([0.0, 0.0, torso_len])
    object.__setattr__(hum, "landmarks", MappingProxyType({k: v for k, v in marks.items()}))
    for v in marks.values():
        v.setflags(write=False)
    return hum


def make_human(spec: Human | HumanConfig | str | os.PathLike | None = None, **overrides) -> Human:
    """Accept a :class:`Human`, a :class:`HumanConfig`, a config name/path or ``None`` (default)."""
    if isinstance(spec, Human):
        if overrides:
            raise ValueError("overrides cannot be applied to an already built Human; pass a config instead")
        return spec
    if isinstance(spec, HumanConfig):
        cfg = spec if not overrides else from_mapping(HumanConfig, {**spec.__dict__, **overrides})
        return build_human(cfg)
    return build_human(HumanConfig.load(spec or "healthy_male", **overrides))
