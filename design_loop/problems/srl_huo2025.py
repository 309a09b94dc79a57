"""The SRL design problem of Huo et al. (2025): the 11 sub-objectives of eq. (4) and Phi of eqs. (1)-(3).

Problems evaluate, optimisers propose (pymoo style): :class:`SRLDesignProblem` has ``n_var = 5``,
bounds ``xl``/``xu`` (Huo eq. 3) and ``evaluate(X)`` vectorised over a population X of shape (pop, 5).
Everything it needs comes from a *reading* ``configs/design/huo2025*.yaml``: every choice the paper leaves open
(normalisation, PF, kappa, |A|, lower-mode joint ranges, the F_H model, the definition of c, the eq. 13 and 18
readings) is a named field there (DESIGN.md decision 14); ``huo2025.yaml`` is the default reading and the others
name their base with ``base:`` and override fields. ``python -m design_loop.readings`` scores them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Literal

import numpy as np

from design_loop.problems.fast_workspace import AffineWorkspace, mvee_population
from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.design import DESIGN_FIELDS, DESIGN_LB, DESIGN_UB, validate_design_array
from srl_gym.ellipsoid import Ellipsoid, mvee, similarity_indices
from srl_gym.errors import ConfigError
from srl_gym.human import Human, make_human
from srl_gym.human_motion import G, STSMotion, TriplePendulum, sts_motion
from srl_gym.kinematics import forward_kinematics, human_arm_chain
from srl_gym.robot import SRLStructure
from srl_gym.statics.sts import STSForceModel, most_demanding_phase, sts_braced_force, with_lower_ranges
from srl_gym.workspace import (
    CaneModel,
    cane_workspace,
    human_hand_workspace,
    sagittal,
    sample_stream,
    uniform_joint_samples,
)

#: The 11 objectives of Huo eq. (4), named as in Fig. 7.
OBJECTIVE_NAMES = ("CD_U", "SMAD_U", "Obl_U", "Vol_U", "CD_L", "SMAD_L", "Obl_L", "Vol_L", "F_STS", "RM", "MI")
#: Which equation each objective implements.
OBJECTIVE_EQUATIONS = ("f1 eq.12", "f2 eq.13", "f3 eq.14", "f4 eq.15", "f1 eq.12", "f2 eq.13", "f3 eq.14",
                       "f4 eq.15", "f5 eq.16", "f6 eq.17", "f7 eq.18")


# ------------------------------------------------------------------------------------------ config
@dataclass(frozen=True)
class WorkspaceConfig:
    n_samples: int = 10_000
    seed: int = 0
    floor: bool = True
    mvee_tol: float = 1e-7

    def __post_init__(self) -> None:
        if self.n_samples < 100:
            raise ConfigError(f"workspace.n_samples = {self.n_samples} is too small (>= 100)")
        if not 0 < self.mvee_tol < 0.1:
            raise ConfigError(f"workspace.mvee_tol = {self.mvee_tol} must be in (0, 0.1)")


@dataclass(frozen=True)
class SRLModesConfig:
    """``lower_ranges_deg``: ranges of the lower-mode free joints {q2: [lo, hi], q3: [lo, hi]} [deg] (hip- and
    knee-like), or None for the structure's ranges shared with the upper mode."""

    lower_ranges_deg: MappingProxyType[str, tuple[float, float]] | None = None

    def lower_ranges(self, structure: SRLStructure) -> np.ndarray | None:
        if self.lower_ranges_deg is None:
            return None
        free = [structure.joint_names[i] for i in structure.free_joints("lower")]
        if set(self.lower_ranges_deg) != set(free):
            raise ConfigError(f"srl.lower_ranges_deg must give exactly the lower-mode joints {free}, "
                              f"got {sorted(self.lower_ranges_deg)}")
        r = np.array([self.lower_ranges_deg[j] for j in free], float)
        if np.any(r[:, 0] >= r[:, 1]):
            raise ConfigError(f"srl.lower_ranges_deg: every range must be [low, high] with low < high, "
                              f"got {r.tolist()}")
        return np.deg2rad(r)


@dataclass(frozen=True)
class HumanArmConfig:
    """W_h (eq. 8): the arm's joints over their ranges; ``ranges_deg`` overrides joint ranges by name (e.g. the
    functional ranges of daily activities instead of the anatomical limits); None keeps the human model's."""

    side: Literal["right", "left"] = "right"
    include_trunk: bool = False
    ranges_deg: MappingProxyType[str, tuple[float, float]] | None = None


@dataclass(frozen=True)
class CaneConfig:
    elbow_fit_deg: float = 20.0
    shoulder_flex_deg: tuple[float, float] = (-30.0, 45.0)
    elbow_flex_deg: tuple[float, float] = (0.0, 60.0)

    def model(self) -> CaneModel:
        return CaneModel(np.deg2rad(self.elbow_fit_deg), tuple(np.deg2rad(self.shoulder_flex_deg)),
                         tuple(np.deg2rad(self.elbow_flex_deg)))


@dataclass(frozen=True)
class STSConfig:
    """Huo's F_H (§II-B-2, eq. 16) readings: the STS keyframes (``motion: config`` = the ones below,
    ``sit_to_stand`` = those of SitToStand-v0, ``configs/envs/sit_to_stand.yaml``) and the fields of
    :class:`srl_gym.statics.sts.STSForceModel`; f5 = kappa / max(F_H, force_floor)."""

    motion: Literal["config", "sit_to_stand"] = "config"
    stages: tuple[float, ...] = (0.0, 0.3, 0.45, 1.0)
    shank_deg: tuple[float, ...] = (0.0, 0.0, 15.0, 0.0)
    knee_deg: tuple[float, ...] = (90.0, 90.0, 85.0, 0.0)
    trunk_lean_deg: tuple[float, ...] = (0.0, 40.0, 45.0, 0.0)
    seat_off: float = 0.3
    postures: Literal["seat_off", "motion", "standing"] = "seat_off"
    n_postures: int = 9
    aggregate: Literal["profile", "min", "mean"] = "profile"
    rule: Literal["vertical", "max_vertical"] = "vertical"
    torque: Literal["rated", "peak"] = "rated"
    own_weight: bool = False
    contact_origin: Literal["ankle", "toes", "pivot"] = "ankle"
    force_cap_bw: float = 1.0
    force_floor: float = 1.0
    kappa_bw: float | None = 1.0
    kappa_n: float | None = None

    def __post_init__(self) -> None:
        if (self.kappa_bw is None) == (self.kappa_n is None):
            raise ConfigError("sts: give exactly one of kappa_bw (body weights) and kappa_n (newtons) for eq. (16)")
        k = self.kappa_bw if self.kappa_n is None else self.kappa_n
        if not k > 0:
            raise ConfigError(f"sts: kappa of eq. (16) must be positive, got {k}")
        if not self.force_floor > 0:
            raise ConfigError(f"sts.force_floor = {self.force_floor} must be > 0 (f5 = kappa / F_H)")

    def sts_motion(self) -> STSMotion:
        if self.motion == "sit_to_stand":
            return sts_motion("sit_to_stand")
        try:
            return STSMotion(tuple(self.stages), tuple(np.deg2rad(self.shank_deg)), tuple(np.deg2rad(self.knee_deg)),
                             tuple(np.deg2rad(self.trunk_lean_deg)), self.seat_off)
        except ValueError as exc:
            raise ConfigError(f"sts: {exc}") from exc

    def force_model(self) -> STSForceModel:
        postures = "motion" if self.postures == "standing" else self.postures
        try:
            return STSForceModel(postures=postures, n_postures=self.n_postures, aggregate=self.aggregate,
                                 rule=self.rule, torque=self.torque, own_weight=self.own_weight,
                                 contact_origin=self.contact_origin, cap_bw=self.force_cap_bw)
        except ValueError as exc:
            raise ConfigError(str(exc)) from exc

    def kappa(self, body_weight: float) -> float:
        """kappa of eq. (16) [N]."""
        return float(self.kappa_n) if self.kappa_n is not None else float(self.kappa_bw) * body_weight


@dataclass(frozen=True)
class MassConfig:
    """``inertia_radius`` (eq. 18): ``sum`` reads r_i = l_1 + ... + l_i, ``printed`` r_i = (l_1 + ... + l_i)^2.
    ``rho`` (eq. 17): the number multiplying the lengths [m]; None = the tube's linear density (kg/m, Table II
    20.8 g per 0.1 m), 1.65 = the "material density" of Table II in g/cm^3 as printed."""

    leg_length: float = 0.9
    inertia_end_effector: str = "rubber_foot"
    inertia_radius: Literal["sum", "printed"] = "sum"
    rho: float | None = None

    def __post_init__(self) -> None:
        if self.rho is not None and not self.rho > 0:
            raise ConfigError(f"mass.rho = {self.rho} must be positive (or null for the tube's linear density)")


@dataclass(frozen=True)
class PhiConfig:
    """Eqs. (1)-(4): d_i = (f_i - ideal_i) / scale_i (``scale: null`` = unscaled), Phi = (sum |d_i|^p)^(1/p) /
    divisor. ``smad`` (eq. 13): ``cosine_distance`` = 1 - |cos angle|, ``printed`` = 1 - cos(|cos angle|)."""

    p: float = 2.0
    divisor: float = 11.0
    ideal: tuple[float, ...] = (0.0,) * 8 + (1.0, 0.0, 0.0)
    scale: tuple[float, ...] | None = None
    smad: Literal["cosine_distance", "printed"] = "cosine_distance"

    def __post_init__(self) -> None:
        if len(self.ideal) != 11:
            raise ConfigError("phi.ideal needs 11 values (one per objective of eq. 4)")
        if self.scale is not None:
            if len(self.scale) != 11:
                raise ConfigError("phi.scale needs 11 values (one per objective of eq. 4) or null (unscaled)")
            if min(self.scale) <= 0:
                raise ConfigError(f"phi.scale values must be positive, got {list(self.scale)}")
        if self.p < 1 or self.divisor <= 0:
            raise ConfigError(f"phi.p must be >= 1 and phi.divisor > 0, got p={self.p}, divisor={self.divisor}")

    @property
    def scale_array(self) -> np.ndarray:
        return np.ones(11) if self.scale is None else np.asarray(self.scale, float)


@dataclass(frozen=True)
class HuoConfig:
    """One reading of the static metrics (``configs/design/huo2025*.yaml``)."""

    name: str = "huo2025"
    description: str = ""
    human: str = "healthy_male"
    robot: str = "srl_huo2025"
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    srl: SRLModesConfig = field(default_factory=SRLModesConfig)
    human_arm: HumanArmConfig = field(default_factory=HumanArmConfig)
    cane: CaneConfig = field(default_factory=CaneConfig)
    sts: STSConfig = field(default_factory=STSConfig)
    mass: MassConfig = field(default_factory=MassConfig)
    phi: PhiConfig = field(default_factory=PhiConfig)

    @classmethod
    def load(cls, name_or_path: str | os.PathLike = "huo2025") -> HuoConfig:
        path = resolve_config_path(name_or_path, "design")
        return from_mapping(cls, load_reading(path), where=str(path))


def load_reading(path, _seen: tuple = ()) -> dict:
    """A reading's YAML mapping with its ``base:`` chain merged in (the file's keys win, nested mappings merge)."""
    data = load_yaml(path)
    base = data.pop("base", None)
    if base is None:
        return data
    bpath = resolve_config_path(base, "design")
    if bpath.resolve() in _seen or bpath.resolve() == path.resolve():
        raise ConfigError(f"{path}: 'base: {base}' makes a cycle")
    return _merge(load_reading(bpath, (*_seen, path.resolve())), data)


def _merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "lower_ranges_deg":
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


def _hand_workspace(human: Human, arm: HumanArmConfig, n: int, seed: int) -> np.ndarray:
    """W_h (eq. 8) with the reading's joint ranges (``human_arm.ranges_deg`` overrides by joint name)."""
    if arm.ranges_deg is None:
        return human_hand_workspace(human, n, seed, arm.side, arm.include_trunk)
    chain = human_arm_chain(human, arm.side, arm.include_trunk)
    lo, hi = chain.lower.copy(), chain.upper.copy()
    for name, (a, b) in arm.ranges_deg.items():
        if name not in chain.names:
            raise ConfigError(f"human_arm.ranges_deg: {name!r} is not a joint of the W_h chain "
                              f"({', '.join(chain.names)})")
        if not a < b:
            raise ConfigError(f"human_arm.ranges_deg.{name}: [{a}, {b}] must be increasing")
        i = chain.names.index(name)
        lo[i], hi[i] = np.deg2rad(a), np.deg2rad(b)
    chain = replace(chain, lower=lo, upper=hi)
    theta = uniform_joint_samples(chain.lower, chain.upper, n, sample_stream(seed, "human_hand"))
    return forward_kinematics(chain, theta)[0]


# ----------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Evaluation:
    """Objectives of a population: ``F`` (pop, 11) in the order of :data:`OBJECTIVE_NAMES`, ``phi`` (pop,)."""

    X: np.ndarray
    F: np.ndarray
    phi: np.ndarray
    braced_force: np.ndarray
    upper: list[Ellipsoid]
    lower: list[Ellipsoid]

    def objectives(self, i: int = 0) -> dict[str, float]:
        return dict(zip(OBJECTIVE_NAMES, self.F[i].tolist()))


class SRLDesignProblem:
    """Huo et al.'s static design problem over x = (l1, l2, l3, l4, c) (eqs. 1-18) under one reading.

    ``evaluate(X)`` returns an :class:`Evaluation`; ``problem(X)`` returns Phi only. Reference workspaces (W_h,
    W_c), the SRL joint samples (common random numbers) and the STS postures are computed once in the constructor.
    """

    n_var = 5
    n_obj = len(OBJECTIVE_NAMES)
    var_names = DESIGN_FIELDS
    objective_names = OBJECTIVE_NAMES
    xl = DESIGN_LB
    xu = DESIGN_UB

    def __init__(self, config: HuoConfig | str | os.PathLike | None = None, chunk: int = 96):
        self.config = config if isinstance(config, HuoConfig) else HuoConfig.load(config or "huo2025")
        cfg = self.config
        self.human: Human = make_human(cfg.human)
        self.structure = SRLStructure.load(cfg.robot)
        if cfg.mass.inertia_end_effector not in self.structure.end_effectors:
            raise ConfigError(f"mass.inertia_end_effector {cfg.mass.inertia_end_effector!r} is not an end "
                              f"effector of {cfg.robot} ({', '.join(self.structure.end_effectors)})")
        self.chunk = int(chunk)
        ws = cfg.workspace
        self.lower_ranges = cfg.srl.lower_ranges(self.structure)
        self.hand_points = _hand_workspace(self.human, cfg.human_arm, ws.n_samples, ws.seed)
        self.cane_points = cane_workspace(self.human, cfg.cane.model(), ws.n_samples, ws.seed, cfg.human_arm.side,
                                          ws.floor)
        self.ref_upper = mvee(self.hand_points, tol=ws.mvee_tol)
        self.ref_lower = mvee(sagittal(self.cane_points), tol=ws.mvee_tol)
        self.ws_upper = AffineWorkspace.build(self.structure, self.human, "upper", ws.n_samples, ws.seed, ws.floor)
        self.ws_lower = AffineWorkspace.build(self.structure, self.human, "lower", ws.n_samples, ws.seed, ws.floor,
                                              ranges=self.lower_ranges, coords=(0, 2))
        self.motion = cfg.sts.sts_motion()
        self.force_model = cfg.sts.force_model()
        mount = self.structure.mount_position(self.human)
        self.pendulum = TriplePendulum.from_human(self.human, mount[[0, 2]])
        self.sts_phase = (1.0 if cfg.sts.postures == "standing" else most_demanding_phase(self.pendulum, self.motion))
        self.body_weight = self.human.mass * G
        self.kappa = cfg.sts.kappa(self.body_weight)
        ee = self.structure.end_effectors[cfg.mass.inertia_end_effector]
        self._inertia_masses = np.array([self.structure.joint_motor(i).mass for i in (1, 2, 3)] + [ee.mass])

    # -------------------------------------------------------------------------------- objectives
    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X).phi

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """All 11 objectives and Phi for a population X (pop, 5) (or one design (5,))."""
        X = validate_design_array(X)
        parts = [self._evaluate_chunk(X[i : i + self.chunk]) for i in range(0, len(X), self.chunk)]
        F = np.concatenate([p[0] for p in parts])
        return Evaluation(X, F, self.phi(F), np.concatenate([p[1] for p in parts]),
                          [e for p in parts for e in p[2]], [e for p in parts for e in p[3]])

    def ellipsoids(self, X: np.ndarray) -> tuple[list[Ellipsoid], list[Ellipsoid]]:
        """MVEE of the upper-limb workspace (3-D) and of the reduced lower-limb workspace (sagittal, 2-D)."""
        L = X[:, :4]
        tol = self.config.workspace.mvee_tol
        up = mvee_population(self.ws_upper.points(L), self.ws_upper.reachable(L), tol)
        lo = mvee_population(self.ws_lower.points(L), self.ws_lower.reachable(L), tol)
        return up, lo

    def _evaluate_chunk(self, X: np.ndarray):
        e_up, e_lo = self.ellipsoids(X)
        F = np.empty((len(X), self.n_obj))
        for d in range(len(X)):
            F[d, 0:4] = similarity_indices(e_up[d], self.ref_upper)
            F[d, 4:8] = similarity_indices(e_lo[d], self.ref_lower)
        if self.config.phi.smad == "printed":
            F[:, 1] = self._smad_printed(e_up, self.ref_upper)
            F[:, 5] = self._smad_printed(e_lo, self.ref_lower)
        fh = self.braced_force(X)
        F[:, 8] = self.f5(fh)
        F[:, 9] = self.f6(X)
        F[:, 10] = self.f7(X)
        return F, fh, e_up, e_lo

    @staticmethod
    def _smad_printed(srl: list[Ellipsoid], ref: Ellipsoid) -> np.ndarray:
        """Eq. (13) as printed, 1 - cos(cos angle), with the axis sign removed (|cos|)."""
        c = np.array([min(abs(float(e.major_axis @ ref.major_axis)), 1.0) for e in srl])
        return 1.0 - np.cos(c)

    def braced_force(self, X: np.ndarray) -> np.ndarray:
        """F_H [N] of Huo §II-B-2 under this reading's force model (``sts``)."""
        X = validate_design_array(X)
        phase = self.sts_phase if self.config.sts.postures in ("seat_off", "standing") else None
        return sts_braced_force(X, self.structure, self.human, self.motion, phase=phase, model=self.force_model,
                                lower_ranges=self.lower_ranges).force

    def f5(self, force: np.ndarray) -> np.ndarray:
        """f5 = kappa / F_H (Huo eq. 16); F_H floored at ``sts.force_floor`` [N]."""
        return self.kappa / np.maximum(force, self.config.sts.force_floor)

    def f6(self, X: np.ndarray) -> np.ndarray:
        """f6 = |sum rho l_i - rho L0| (Huo eq. 17), rho = the tube's linear density [kg]."""
        rho = self.config.mass.rho or self.structure.link_tube.linear_density
        return np.abs(rho * X[:, :4].sum(axis=1) - rho * self.config.mass.leg_length)

    def f7(self, X: np.ndarray) -> np.ndarray:
        """f7 = sum_i m_{i+1} r_i^2 about q1 (Huo eq. 18) [kg m^2 with ``inertia_radius: sum``].

        ``sum``: r_i = l_1 + ... + l_i (the printed r_i = (sum l_j)^2 would make f7 a fourth power of length;
        ``printed`` uses it as printed). m_2..m_4 are the joint modules of q2..q4, m_5 the end effector; link
        masses are neglected as the paper says.
        """
        r = np.cumsum(X[:, :4], axis=1)
        if self.config.mass.inertia_radius == "printed":
            r = r**2
        return (self._inertia_masses * r**2).sum(axis=1)

    def phi(self, F: np.ndarray) -> np.ndarray:
        """Phi = I_GD(D(x)) (Huo eqs. 1, 3, 4): (sum_i |d_i|^p)^(1/p) / |A|, d_i = (f_i - PF_i) / scale_i."""
        ph = self.config.phi
        D = (np.atleast_2d(F) - np.asarray(ph.ideal)) / ph.scale_array
        return (np.abs(D) ** ph.p).sum(axis=1) ** (1.0 / ph.p) / ph.divisor

    def distances(self, F: np.ndarray) -> np.ndarray:
        """The d_i of eq. (4) after this reading's normalisation, (n, 11)."""
        ph = self.config.phi
        return (np.atleast_2d(F) - np.asarray(ph.ideal)) / ph.scale_array

    def with_phi(self, **changes) -> SRLDesignProblem:
        """A copy with a different Phi normalisation (workspaces and references are shared)."""
        new = object.__new__(SRLDesignProblem)
        new.__dict__.update(self.__dict__)
        new.config = replace(self.config, phi=replace(self.config.phi, **changes))
        return new

    def workspace(self, X: np.ndarray, mode: str) -> tuple[np.ndarray, np.ndarray]:
        """Every sample's tool point (D, N, 3) and the floor rule's mask (D, N) of ``mode`` (for figures)."""
        X = validate_design_array(X)
        ws = self.config.workspace
        ranges = self.lower_ranges if mode == "lower" else None
        aw = AffineWorkspace.build(self.structure, self.human, mode, ws.n_samples, ws.seed, ws.floor, ranges=ranges)
        return aw.points(X[:, :4]).transpose(0, 2, 1), aw.reachable(X[:, :4])

    def ik_structure(self) -> SRLStructure:
        """The structure with this reading's lower-mode joint ranges (what F_H's inverse kinematics uses)."""
        return with_lower_ranges(self.structure, self.lower_ranges)

    def calibrate_scales(self, n: int = 256, seed: int = 0) -> np.ndarray:
        """Per-objective scale = median |f_i - PF_i| over ``n`` uniform random designs (the ``phi.scale`` of
        ``huo2025_issue3.yaml`` comes from this with n = 256, seed = 0)."""
        rng = np.random.default_rng(seed)
        X = rng.uniform(self.xl, self.xu, size=(n, self.n_var))
        F = self.evaluate(X).F
        dev = np.abs(F - np.asarray(self.config.phi.ideal))
        return np.median(dev, axis=0)
