"""The SRL's kinematic structure and parts as data (``configs/robots/*.yaml``), and its mass properties.

One structure feeds the static metrics (kinematics, statics, mass, inertia) and the MuJoCo builder
(DESIGN.md decision 1). Frames follow :mod:`srl_gym.human`: x forward, y left, z up; the mount frame
is the pelvis frame translated to the q1 pivot. The YAML is written for an SRL on the right side and
mirrored for the left.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np

from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.design import SRLDesign
from srl_gym.errors import ConfigError
from srl_gym.human import SIDE_SIGN, Human, Side, mirror_axis

Mode = Literal["upper", "lower"]
MODES: tuple[Mode, Mode] = ("upper", "lower")


@dataclass(frozen=True)
class Motor:
    """A joint module (Huo Table II)."""

    label: str
    mass: float  # [kg]
    rated_torque: float  # [N m]
    peak_torque: float  # [N m]
    rated_speed_rpm: float  # [rev/min]
    diameter: float  # [m]
    length: float  # [m], along the joint axis
    armature: float  # reflected rotor inertia [kg m^2]
    damping: float  # joint viscous friction [N m s/rad]

    def __post_init__(self) -> None:
        for k in ("mass", "rated_torque", "peak_torque", "rated_speed_rpm", "diameter", "length"):
            if getattr(self, k) <= 0:
                raise ConfigError(f"motor {self.label!r}: {k} must be positive, got {getattr(self, k)}")
        if self.peak_torque < self.rated_torque:
            raise ConfigError(
                f"motor {self.label!r}: peak_torque {self.peak_torque} < rated_torque {self.rated_torque}"
            )

    @property
    def rated_speed(self) -> float:
        """Rated speed [rad/s]."""
        return self.rated_speed_rpm * 2.0 * math.pi / 60.0


@dataclass(frozen=True)
class JointSpec:
    name: str
    axis: tuple[float, float, float]
    range_deg: tuple[float, float]
    motor: str

    def __post_init__(self) -> None:
        if not self.range_deg[0] < self.range_deg[1]:
            raise ConfigError(f"joint {self.name}: range_deg must be increasing, got {list(self.range_deg)}")
        if np.linalg.norm(self.axis) < 1e-9:
            raise ConfigError(f"joint {self.name}: axis must be non-zero")


@dataclass(frozen=True)
class Mount:
    forward: float  # [m] in front of the hip-joint line
    lateral_clearance: float  # [m] beyond half the bitrochanteric width
    height_above_hip: float  # [m] above the hip-joint line


@dataclass(frozen=True)
class LinkTube:
    linear_density: float  # [kg/m]
    material_density: float  # [kg/m^3]
    outer_diameter: float  # [m]

    @property
    def inner_diameter(self) -> float:
        """Inner diameter giving the tube its linear density at the material density [m]."""
        area = self.linear_density / self.material_density
        d2 = self.outer_diameter**2 - 4.0 * area / math.pi
        if d2 <= 0:
            raise ConfigError(
                f"link tube: outer_diameter {self.outer_diameter} m is too small for "
                f"{self.linear_density} kg/m at {self.material_density} kg/m^3"
            )
        return math.sqrt(d2)


@dataclass(frozen=True)
class Base:
    mass: float
    size: tuple[float, float, float]


@dataclass(frozen=True)
class EndEffector:
    label: str
    mass: float
    shape: Literal["box", "sphere"]
    size: tuple[float, ...]
    friction: float

    def __post_init__(self) -> None:
        need = 3 if self.shape == "box" else 1
        if len(self.size) != need:
            raise ConfigError(
                f"end effector {self.label!r}: a {self.shape} needs {need} size values, got {list(self.size)}"
            )

    @property
    def tube_inset(self) -> float:
        """How far the effector covers the end of link 4, measured back from the tool point [m].

        A box gripper's tip is the tool point; a sphere foot is centred on it.
        """
        return self.size[2] if self.shape == "box" else 0.0

    @property
    def contact_offset(self) -> float:
        """Height of the tool point above flat ground when the effector stands on it [m] (sphere radius)."""
        return self.size[0] if self.shape == "sphere" else 0.0


@dataclass(frozen=True)
class ModeSpec:
    end_effector: str
    locked_deg: MappingProxyType[str, float]


@dataclass(frozen=True)
class SRLStructure:
    """Kinematic structure, motors and parts of the SRL (``configs/robots/srl_huo2025.yaml``)."""

    name: str
    source: str
    mount: Mount
    joints: tuple[JointSpec, ...]
    motors: MappingProxyType[str, Motor]
    link_tube: LinkTube
    base: Base
    end_effectors: MappingProxyType[str, EndEffector]
    modes: MappingProxyType[str, ModeSpec]

    def __post_init__(self) -> None:
        if len(self.joints) != 4:
            raise ConfigError(f"the SRL has 4 joints (Huo Fig. 2), the structure lists {len(self.joints)}")
        names = [j.name for j in self.joints]
        for j in self.joints:
            if j.motor not in self.motors:
                raise ConfigError(f"joint {j.name}: unknown motor {j.motor!r} (defined: {', '.join(self.motors)})")
        for m in MODES:
            if m not in self.modes:
                raise ConfigError(f"structure lacks mode {m!r}")
        for m, spec in self.modes.items():
            if spec.end_effector not in self.end_effectors:
                raise ConfigError(f"mode {m}: unknown end effector {spec.end_effector!r}")
            for j in spec.locked_deg:
                if j not in names:
                    raise ConfigError(f"mode {m}: locked joint {j!r} is not one of {names}")
        _ = self.link_tube.inner_diameter

    @classmethod
    def load(cls, name_or_path: str | os.PathLike = "srl_huo2025") -> SRLStructure:
        path = resolve_config_path(name_or_path, "robots")
        return from_mapping(cls, load_yaml(path), where=str(path))

    # ------------------------------------------------------------------ geometry
    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def joint_motor(self, i: int) -> Motor:
        return self.motors[self.joints[i].motor]

    def axes(self, side: Side) -> np.ndarray:
        """Unit joint axes at the zero configuration, shape (4, 3), for an SRL on ``side``."""
        return np.stack([mirror_axis(np.asarray(j.axis) / np.linalg.norm(j.axis), side) for j in self.joints])

    def joint_ranges(self) -> np.ndarray:
        """Joint ranges [rad], shape (4, 2)."""
        return np.deg2rad(np.array([j.range_deg for j in self.joints], dtype=float))

    def mount_position(self, human: Human, side: Side | None = None) -> np.ndarray:
        """q1 pivot in the pelvis frame: above the pelvis, on the side of the impaired limb (Huo §II-A)."""
        side = side or human.config.impaired_side
        y = SIDE_SIGN[side] * (0.5 * human.dims["hip_width"] + self.mount.lateral_clearance)
        return np.array([self.mount.forward, y, self.mount.height_above_hip])

    def mode(self, mode: Mode) -> ModeSpec:
        if mode not in self.modes:
            raise ValueError(f"SRL mode must be one of {list(self.modes)}, got {mode!r}")
        return self.modes[mode]

    def locked(self, mode: Mode) -> dict[int, float]:
        """Locked joint index -> angle [rad] of ``mode``."""
        spec = self.mode(mode)
        return {self.joint_names.index(k): math.radians(v) for k, v in spec.locked_deg.items()}

    def free_joints(self, mode: Mode) -> tuple[int, ...]:
        """Indices of the joints that move in ``mode``."""
        lk = self.locked(mode)
        return tuple(i for i in range(4) if i not in lk)


# ---------------------------------------------------------------------------- mass properties
@dataclass(frozen=True)
class Part:
    """A rigid part of an SRL body, in that body's frame (origin at the body's joint)."""

    name: str
    body: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3 about the part's CoM, body axes


def _cylinder_inertia(mass: float, radius: float, length: float, axis: np.ndarray) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    i_ax = 0.5 * mass * radius**2
    i_perp = mass * (3.0 * radius**2 + length**2) / 12.0
    return i_perp * np.eye(3) + (i_ax - i_perp) * np.outer(a, a)


def _tube_inertia(mass: float, r_out: float, r_in: float, length: float) -> np.ndarray:
    s = r_out**2 + r_in**2
    i_perp = mass * (3.0 * s + length**2) / 12.0
    return np.diag([i_perp, i_perp, 0.5 * mass * s])


def srl_parts(structure: SRLStructure, design: SRLDesign, mode: Mode, side: Side) -> list[Part]:
    """Every massive part of the SRL: harness base, motor modules, carbon links, end effector.

    Link masses follow the link lengths (linear density of Huo Table II); motor masses per joint from
    Table II. Bodies: ``base`` (at the q1 pivot, fixed to the pelvis), ``link1..link4`` (origin at
    joint i; link i runs from joint i to joint i+1 / the tool point along -z at zero configuration) and
    ``end_effector`` (fixed to link 4, origin on the tool point).
    """
    axes = structure.axes(side)
    tube = structure.link_tube
    ro, ri = 0.5 * tube.outer_diameter, 0.5 * tube.inner_diameter
    b = structure.base
    parts = [Part("harness", "base", b.mass, np.zeros(3), np.diag(_box_diag(b.mass, b.size)))]
    for i, length in enumerate(design.link_lengths):
        body = f"link{i + 1}"
        motor = structure.joint_motor(i)
        parts.append(
            Part(f"motor{i + 1}", body, motor.mass, np.zeros(3),
                 _cylinder_inertia(motor.mass, 0.5 * motor.diameter, motor.length, axes[i]))
        )
        m_link = tube.linear_density * length
        parts.append(Part(f"tube{i + 1}", body, m_link, np.array([0.0, 0.0, -0.5 * length]),
                          _tube_inertia(m_link, ro, ri, length)))
    ee = structure.end_effectors[structure.mode(mode).end_effector]
    # The end effector is its own body with its origin on the tool point (the end of link 4).
    if ee.shape == "box":
        com = np.array([0.0, 0.0, 0.5 * ee.size[2]])
        inertia = np.diag(_box_diag(ee.mass, ee.size))
    else:
        com = np.zeros(3)
        inertia = 0.4 * ee.mass * ee.size[0] ** 2 * np.eye(3)
    parts.append(Part("end_effector", "end_effector", ee.mass, com, inertia))
    return parts


def _box_diag(mass: float, size) -> np.ndarray:
    dx, dy, dz = size
    return mass / 12.0 * np.array([dy**2 + dz**2, dx**2 + dz**2, dx**2 + dy**2])


def combine_parts(parts: list[Part]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, CoM and inertia tensor about the CoM of rigidly joined parts (parallel-axis theorem)."""
    m = sum(p.mass for p in parts)
    com = sum(p.mass * p.com for p in parts) / m
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return m, com, inertia


def body_mass_properties(parts: list[Part]) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Per body: (mass, CoM, inertia about CoM) in the body frame."""
    bodies: dict[str, list[Part]] = {}
    for p in parts:
        bodies.setdefault(p.body, []).append(p)
    return {name: combine_parts(ps) for name, ps in bodies.items()}


def srl_total_mass(structure: SRLStructure, design: SRLDesign, mode: Mode = "upper") -> float:
    """Total SRL mass [kg] = harness + motor modules + links (rho * sum l_i) + end effector."""
    ee = structure.end_effectors[structure.mode(mode).end_effector]
    motors = sum(structure.joint_motor(i).mass for i in range(4))
    return structure.base.mass + motors + structure.link_tube.linear_density * design.total_length + ee.mass
