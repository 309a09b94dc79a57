"""The SRL design problem of Huo et al. (2025): the 11 sub-objectives of eq. (4) and Phi of eqs. (1)-(3).

Problems evaluate, optimisers propose (pymoo style): :class:`SRLDesignProblem` has ``n_var = 5``,
bounds ``xl``/``xu`` (Huo eq. 3) and ``evaluate(X)`` vectorised over a population X of shape (pop, 5).
Everything it needs comes from ``configs/design/huo2025.yaml``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.design import DESIGN_FIELDS, DESIGN_LB, DESIGN_UB, validate_design_array
from srl_gym.ellipsoid import Ellipsoid, mvee, mvee_batch, similarity_indices
from srl_gym.errors import ConfigError
from srl_gym.human import Human, make_human
from srl_gym.human_motion import G, STSMotion, TriplePendulum
from srl_gym.robot import SRLStructure
from srl_gym.statics.sts import most_demanding_phase, sts_braced_force
from srl_gym.workspace import CaneModel, cane_workspace, human_hand_workspace, sagittal, srl_workspace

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
class HumanArmConfig:
    side: Literal["right", "left"] = "right"
    include_trunk: bool = False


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
    stages: tuple[float, ...] = (0.0, 0.3, 0.45, 1.0)
    shank_deg: tuple[float, ...] = (0.0, 0.0, 15.0, 0.0)
    knee_deg: tuple[float, ...] = (90.0, 90.0, 85.0, 0.0)
    trunk_lean_deg: tuple[float, ...] = (0.0, 40.0, 45.0, 0.0)
    seat_off: float = 0.3
    torque: Literal["rated", "peak"] = "rated"
    force_cap_bw: float = 1.0
    force_floor: float = 1.0
    kappa_bw: float = 1.0

    def motion(self) -> STSMotion:
        try:
            return STSMotion(tuple(self.stages), tuple(np.deg2rad(self.shank_deg)), tuple(np.deg2rad(self.knee_deg)),
                             tuple(np.deg2rad(self.trunk_lean_deg)), self.seat_off)
        except ValueError as exc:
            raise ConfigError(f"sts: {exc}") from exc


@dataclass(frozen=True)
class MassConfig:
    leg_length: float = 0.9
    inertia_end_effector: str = "rubber_foot"


@dataclass(frozen=True)
class PhiConfig:
    p: float = 2.0
    divisor: float = 11.0
    ideal: tuple[float, ...] = (0.0,) * 8 + (1.0, 0.0, 0.0)
    scale: tuple[float, ...] = (1.0,) * 11

    def __post_init__(self) -> None:
        for name in ("ideal", "scale"):
            if len(getattr(self, name)) != 11:
                raise ConfigError(f"phi.{name} needs 11 values (one per objective of eq. 4)")
        if min(self.scale) <= 0:
            raise ConfigError(f"phi.scale values must be positive, got {list(self.scale)}")
        if self.p < 1 or self.divisor <= 0:
            raise ConfigError(f"phi.p must be >= 1 and phi.divisor > 0, got p={self.p}, divisor={self.divisor}")


@dataclass(frozen=True)
class HuoConfig:
    """Everything the static metrics depend on (``configs/design/huo2025.yaml``)."""

    human: str = "healthy_male"
    robot: str = "srl_huo2025"
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    human_arm: HumanArmConfig = field(default_factory=HumanArmConfig)
    cane: CaneConfig = field(default_factory=CaneConfig)
    sts: STSConfig = field(default_factory=STSConfig)
    mass: MassConfig = field(default_factory=MassConfig)
    phi: PhiConfig = field(default_factory=PhiConfig)

    @classmethod
    def load(cls, name_or_path: str | os.PathLike = "huo2025") -> HuoConfig:
        path = resolve_config_path(name_or_path, "design")
        return from_mapping(cls, load_yaml(path), where=str(path))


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
    """Huo et al.'s static design problem over x = (l1, l2, l3, l4, c) (eqs. 1-18).

    ``evaluate(X)`` returns an :class:`Evaluation`; ``problem(X)`` returns Phi only. Reference
    workspaces (W_h, W_c) and the STS posture are computed once in the constructor.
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
        self.chunk = chunk
        ws = cfg.workspace
        self.hand_points = human_hand_workspace(self.human, ws.n_samples, ws.seed, cfg.human_arm.side,
                                                cfg.human_arm.include_trunk)
        self.cane_points = cane_workspace(self.human, cfg.cane.model(), ws.n_samples, ws.seed, cfg.human_arm.side,
                                          ws.floor)
        self.ref_upper = mvee(self.hand_points, tol=ws.mvee_tol)
        self.ref_lower = mvee(sagittal(self.cane_points), tol=ws.mvee_tol)
        self.motion = cfg.sts.motion()
        mount = self.structure.mount_position(self.human)
        self.pendulum = TriplePendulum.from_human(self.human, mount[[0, 2]])
        self.sts_phase = most_demanding_phase(self.pendulum, self.motion)
        self.body_weight = self.human.mass * G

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

    def _evaluate_chunk(self, X: np.ndarray):
        ws = self.config.workspace
        up = srl_workspace(X, self.structure, self.human, "upper", ws.n_samples, ws.seed, ws.floor)
        lo = srl_workspace(X, self.structure, self.human, "lower", ws.n_samples, ws.seed, ws.floor)
        e_up = mvee_batch([up.design_points(d) for d in range(len(X))], tol=ws.mvee_tol)
        e_lo = mvee_batch([sagittal(lo.design_points(d)) for d in range(len(X))], tol=ws.mvee_tol)
        F = np.empty((len(X), self.n_obj))
        for d in range(len(X)):
            F[d, 0:4] = similarity_indices(e_up[d], self.ref_upper)
            F[d, 4:8] = similarity_indices(e_lo[d], self.ref_lower)
        fh = self.braced_force(X)
        F[:, 8] = self.f5(fh)
        F[:, 9] = self.f6(X)
        F[:, 10] = self.f7(X)
        return F, fh, e_up, e_lo

    def braced_force(self, X: np.ndarray) -> np.ndarray:
        """F_H [N] at the most demanding STS posture (Huo §II-B-2), capped at ``force_cap_bw`` body weights."""
        s = self.config.sts
        return sts_braced_force(X, self.structure, self.human, self.motion, self.sts_phase, s.torque,
                                cap=s.force_cap_bw * self.body_weight).force

    def f5(self, force: np.ndarray) -> np.ndarray:
        """f5 = kappa / F_H (Huo eq. 16), kappa = ``kappa_bw`` body weights; F_H floored at ``force_floor``."""
        s = self.config.sts
        return s.kappa_bw * self.body_weight / np.maximum(force, s.force_floor)

    def f6(self, X: np.ndarray) -> np.ndarray:
        """f6 = |sum rho l_i - rho L0| (Huo eq. 17), rho = the tube's linear density [kg]."""
        rho = self.structure.link_tube.linear_density
        return np.abs(rho * X[:, :4].sum(axis=1) - rho * self.config.mass.leg_length)

    def f7(self, X: np.ndarray) -> np.ndarray:
        """f7 = sum_i m_{i+1} r_i^2 about q1 (Huo eq. 18), r_i = l_1 + ... + l_i [kg m^2].

        The printed r_i = (sum l_j)^2 would make f7 a fourth power of length; read as r_i = sum l_j.
        m_2..m_4 are the joint modules of q2..q4, m_5 the end effector; link masses are neglected.
        """
        masses = np.array([self.structure.joint_motor(i).mass for i in (1, 2, 3)]
                          + [self.structure.end_effectors[self.config.mass.inertia_end_effector].mass])
        r = np.cumsum(X[:, :4], axis=1)
        return (masses * r**2).sum(axis=1)

    def phi(self, F: np.ndarray) -> np.ndarray:
        """Phi = I_GD(D(x)) (Huo eqs. 1, 3, 4): (sum_i d_i^p)^(1/p) / |A|, d_i = (f_i - PF_i) / scale_i."""
        ph = self.config.phi
        D = (np.atleast_2d(F) - np.asarray(ph.ideal)) / np.asarray(ph.scale)
        return (np.abs(D) ** ph.p).sum(axis=1) ** (1.0 / ph.p) / ph.divisor

    def with_phi(self, **changes) -> SRLDesignProblem:
        """A copy with a different Phi normalisation (workspaces and references are shared)."""
        new = object.__new__(SRLDesignProblem)
        new.__dict__.update(self.__dict__)
        new.config = replace(self.config, phi=replace(self.config.phi, **changes))
        return new

    def calibrate_scales(self, n: int = 256, seed: int = 0) -> np.ndarray:
        """Per-objective scale = median |f_i - PF_i| over ``n`` uniform random designs (the shipped
        ``phi.scale`` comes from this with n = 256, seed = 0)."""
        rng = np.random.default_rng(seed)
        X = rng.uniform(self.xl, self.xu, size=(n, self.n_var))
        F = self.evaluate(X).F
        dev = np.abs(F - np.asarray(self.config.phi.ideal))
        return np.median(dev, axis=0)
