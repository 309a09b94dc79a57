"""WELiBot (Jiang et al., Robotica 2025): the 4R-5R parallel upper-limb assist mechanism on an arc rail.

Kinematics (§3.2, eqs. 20-28), mobility (§3.1, eqs. 16-19), workspace bounds (§3.3, eqs. 29-36) and
statics (§4, eqs. 37-44), vectorised over leading array dimensions where it matters.

Geometry (frame O-XYZ of the paper's Figs. 4 and 6; every angle in radians):

* the sliders move on an arc rail about the Z axis through O: ``theta11`` (slider 1) and ``theta12``
  (slider 2), measured from X in the XY plane; ``A_1 = l11 e(theta11)`` and ``A_2 = l12 e(theta12)`` lie in
  the rail plane Z = 0 (``e(t) = (cos t, sin t, 0)``);
* limb 1 is planar in the vertical plane through O along ``u = e(theta11)``: the active hinge A_1 (angle
  ``theta21`` of A_1B_1 above the rail plane), passive hinges B_1 and C_1, all about ``s_21 = u x Z``;
* limb 2: a passive vertical hinge at A_2 turns its plane to the direction ``d = e(theta11 - alpha)`` of
  A_2C_2; passive hinges A_2, B_2, C_2 about ``d x Z``;
* the end effector keeps the yaw of slider 1 (it rotates about Z only, eq. 19): P sits ``le`` from the line
  OC_1 (to the +e(theta11 + pi/2) side) and ``le`` from the line A_2C_2, at the height of C_1 and C_2.

The active joints are ``theta = (theta11, theta21, theta12)`` in this order everywhere.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace

import numpy as np

from srl_gym.config import load_yaml, resolve_config_path
from srl_gym.errors import ConfigError

Z_AXIS = np.array([0.0, 0.0, 1.0])
GRAVITY = np.array([0.0, 0.0, -9.81])
LINKS = ("SA1", "AB1", "BC1", "SA2", "AB2", "BC2", "E")
JOINTS = ("S1", "A1", "B1", "C1", "S2", "A2", "B2", "C2")  # the unknown wrenches of eqs. 37-44, in order


def _e(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    return np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=-1)


@dataclass(frozen=True)
class WELiBotParams:
    """Mechanism constants (Table I) and the assumed masses, rail and motor limits."""

    l11: float = 0.266
    l21: float = 0.250
    l31: float = 0.250
    l12: float = 0.280
    l22: float = 0.280
    l32: float = 0.280
    le: float = 0.037
    alpha: float = np.deg2rad(30.0)
    rail_radius: float = 0.20
    rail_arc: tuple[float, float] = (np.deg2rad(-15.0), np.deg2rad(150.0))
    min_slider_gap: float = 0.0
    masses: dict = field(default_factory=lambda: dict(SA1=0.40, AB1=0.12, BC1=0.10, SA2=0.30, AB2=0.10,
                                                      BC2=0.10, E=0.15))
    torque_limits: tuple[float, float, float] = (12.0, 15.0, 12.0)  # slider 1, A_1, slider 2 [N m]
    source: str = ""

    def __post_init__(self) -> None:
        for n in ("l11", "l21", "l31", "l12", "l22", "l32", "rail_radius"):
            v = getattr(self, n)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"WELiBot {n} must be a positive length in metres, got {v!r}")
        if not (np.isfinite(self.le) and 0 <= self.le < self.l12):
            raise ConfigError(f"WELiBot le must be in [0, l12 = {self.l12}) m, got {self.le!r}")
        if not (0 < self.alpha < np.pi / 2):
            raise ConfigError(f"WELiBot alpha must be in (0, 90) deg, got {np.rad2deg(self.alpha):.3f} deg")
        lo, hi = self.rail_arc
        if not (lo < hi and hi - lo <= 2 * np.pi):
            raise ConfigError(f"WELiBot rail_arc must be (low, high) with low < high within 360 deg, got "
                              f"{np.rad2deg(self.rail_arc).tolist()} deg")
        if set(self.masses) != set(LINKS) or any(not (np.isfinite(m) and m >= 0) for m in self.masses.values()):
            raise ConfigError(f"WELiBot masses must give a mass >= 0 kg for each of {LINKS}, got {self.masses!r}")
        if len(self.torque_limits) != 3 or any(not (t > 0) for t in self.torque_limits):
            raise ConfigError(f"WELiBot torque_limits must be 3 positive values [N m], got {self.torque_limits!r}")

    @classmethod
    def load(cls, name_or_path: str | os.PathLike = "welibot_jiang2025", **overrides) -> WELiBotParams:
        """Parameters from ``configs/robots/<name>.yaml`` (angles in degrees there), then ``overrides``."""
        raw = dict(load_yaml(resolve_config_path(name_or_path, "robots")))
        known = {"name", "source", "l11", "l21", "l31", "l12", "l22", "l32", "le", "alpha_deg", "rail_radius",
                 "rail_arc_deg", "min_slider_gap_deg", "masses", "torque_limits"}
        unknown = set(raw) - known
        if unknown:
            raise ConfigError(f"{name_or_path}: unknown keys {sorted(unknown)}; allowed: {sorted(known)}")
        kw = {k: float(raw[k]) for k in ("l11", "l21", "l31", "l12", "l22", "l32", "le", "rail_radius") if k in raw}
        if "alpha_deg" in raw:
            kw["alpha"] = float(np.deg2rad(raw["alpha_deg"]))
        if "rail_arc_deg" in raw:
            kw["rail_arc"] = tuple(float(v) for v in np.deg2rad(raw["rail_arc_deg"]))
        if "min_slider_gap_deg" in raw:
            kw["min_slider_gap"] = float(np.deg2rad(raw["min_slider_gap_deg"]))
        if "masses" in raw:
            kw["masses"] = {k: float(v) for k, v in raw["masses"].items()}
        if "torque_limits" in raw:
            t = raw["torque_limits"]
            kw["torque_limits"] = (float(t["slider1"]), float(t["A1"]), float(t["slider2"]))
        kw["source"] = str(raw.get("source", ""))
        return replace(cls(**kw), **overrides) if overrides else cls(**kw)


@dataclass(frozen=True)
class StaticsResult:
    """Solution of the linear system of eqs. (37)-(44)."""

    forces: dict  # joint -> force [N] exerted by the proximal link on the distal one
    moments: dict  # joint -> moment [N m] likewise
    torques: np.ndarray  # active-joint torques (slider 1 about Z through O, A_1 about s_21, slider 2) [N m]
    residuals: dict  # link -> max |residual| of its 6 equilibrium equations
    n_unknowns: int
    n_equations: int


class WELiBot:
    """Kinematics, workspace and statics of one WELiBot."""

    def __init__(self, params: WELiBotParams | str | None = None):
        self.p = params if isinstance(params, WELiBotParams) else WELiBotParams.load(params or "welibot_jiang2025")

    # ------------------------------------------------------------------ forward displacement, eqs. 20-23
    def _q_point(self, th11, th12):
        """Point Q (eq. 20) in the rotation-invariant form: X_Q' = l12 sin(theta12 - theta11 + alpha) / sin
        alpha along e(theta11) (eq. 29 rotated by theta11; equal to eq. 20 where its tangents exist)."""
        p = self.p
        rq = p.l12 * np.sin(th12 - th11 + p.alpha) / np.sin(p.alpha)
        return rq[..., None] * _e(th11)

    def xy(self, th11, th12) -> np.ndarray:
        """XY of the end effector from the slider angles alone (eqs. 20-21), shape (..., 2)."""
        p = self.p
        Q = self._q_point(np.asarray(th11, float), np.asarray(th12, float))
        P = Q - p.le / np.sin(p.alpha / 2) * _e(np.asarray(th11) - p.alpha / 2)
        return P[..., :2]

    def forward(self, theta) -> np.ndarray:
        """End-effector position P (..., 3) [m] from the active joints (eqs. 20-23); NaN where limb 1 cannot
        close (eq. 22 has no real root) or limb 2 cannot reach C_2."""
        th = np.asarray(theta, dtype=float)
        th11, th21, th12 = th[..., 0], th[..., 1], th[..., 2]
        p = self.p
        xy = self.xy(th11, th12)
        uP = xy[..., 0] * np.cos(th11) + xy[..., 1] * np.sin(th11)  # eq. 23: |P| cos(atan(Y/X) - theta11)
        uB = p.l11 + p.l21 * np.cos(th21)
        zB = p.l21 * np.sin(th21)
        with np.errstate(invalid="ignore"):
            zP = np.sqrt(p.l31**2 - (uP - uB) ** 2) + zB  # eq. 22
        P = np.concatenate([xy, zP[..., None]], axis=-1)
        ok = self._limb2_reaches(P, th11, th12)
        return np.where(ok[..., None], P, np.nan)

    def _c2(self, P, th11):
        """C_2: the foot of P on the line A_2C_2 (P + le n, n the unit normal of d; the terms of eq. 35)."""
        a = np.asarray(th11) - self.p.alpha
        n = np.stack([-np.sin(a), np.cos(a), np.zeros_like(a)], axis=-1)
        return P + self.p.le * n

    def _limb2_reaches(self, P, th11, th12):
        p = self.p
        with np.errstate(invalid="ignore"):
            dist = np.linalg.norm(self._c2(P, th11) - p.l12 * _e(th12), axis=-1)
            return np.isfinite(P).all(axis=-1) & (dist <= p.l22 + p.l32 + 1e-12) & (dist >= abs(p.l22 - p.l32) - 1e-12)

    # ------------------------------------------------------------------ inverse displacement, eqs. 24-28
    def inverse(self, P) -> np.ndarray:
        """Active joints (..., 3) for end-effector positions P (..., 3) on the outside-rail branch (the
        negative root of eq. 26) and limb 1's branch of eq. 27; NaN where P is unreachable."""
        P = np.asarray(P, dtype=float)
        p = self.p
        X, Y, Z = P[..., 0], P[..., 1], P[..., 2]
        r = np.hypot(X, Y)
        with np.errstate(invalid="ignore", divide="ignore"):
            th11 = np.arctan2(Y, X) - np.arcsin(p.le / r)  # eq. 24 (printed tan^-1(X/Y): see paper_mapping)
            k = p.le / np.sin(p.alpha / 2)
            XQ = X + k * np.cos(th11 - p.alpha / 2)  # eq. 25 (printed Y_Q = X_P + ...: a typo for Y_P)
            YQ = Y + k * np.sin(th11 - p.alpha / 2)
            c = (YQ * np.cos(th11 - p.alpha) - XQ * np.sin(th11 - p.alpha)) / p.l12
            th12 = -np.arccos(c) + th11 - p.alpha + np.pi / 2  # eq. 26, negative root (A_2B_2 outside the rail)
            uAR = r * np.cos(np.arctan2(Y, X) - th11) - p.l11  # eq. 28
            d = np.hypot(uAR, Z)
            th21 = np.arctan2(Z, uAR) - np.arccos((uAR**2 + Z**2 + p.l21**2 - p.l31**2) / (2 * p.l21 * d))  # eq. 27
        th = np.stack([th11, th21, th12], axis=-1)
        gap = np.angle(np.exp(1j * (th12 - th11)))  # sliders ordered theta11 < theta12 (§3.3), within eq. 31's range
        with np.errstate(invalid="ignore"):
            ordered = (gap >= p.min_slider_gap - 1e-12) & (gap <= np.pi / 2 - p.alpha + 1e-12)
        ok = self._limb2_reaches(P, th11, th12) & np.isfinite(th).all(axis=-1) & ordered
        return np.where(ok[..., None], th, np.nan)

    def on_branch(self, theta) -> np.ndarray:
        """True where the configuration of ``theta`` is the one :meth:`inverse` returns (eq. 22's upper root
        coincides with eq. 27's elbow; theta12 on eq. 26's negative root, 0 <= theta12 - theta11 <= pi/2 - alpha)."""
        th = np.asarray(theta, dtype=float)
        P = self.forward(th)
        back = self.inverse(P)
        diff = np.angle(np.exp(1j * (back - th)))
        return np.isfinite(P).all(axis=-1) & (np.abs(diff) < 1e-6).all(axis=-1)

    # ------------------------------------------------------------------ all joints
    def joint_positions(self, theta) -> dict[str, np.ndarray]:
        """Every joint centre, P and the passive angles for one configuration (used by the statics and by the
        MuJoCo builder). Passive angles: ``theta31`` (B_1, relative), ``theta41`` (C_1, keeps E level),
        ``psi2`` (vertical hinge at A_2, relative to OA_2), ``theta22`` (A_2), ``theta32`` (B_2), ``theta42`` (C_2)."""
        th = np.asarray(theta, dtype=float)
        if th.shape != (3,):
            raise ValueError(f"joint_positions takes one configuration of shape (3,), got {th.shape}")
        P = self.forward(th)
        if not np.isfinite(P).all():
            raise ValueError(f"WELiBot configuration {np.rad2deg(th).round(3).tolist()} deg cannot be assembled")
        p = self.p
        th11, th21, th12 = th
        u, z = _e(th11), Z_AXIS
        S1, A1 = p.rail_radius * u, p.l11 * u
        B1 = A1 + p.l21 * (np.cos(th21) * u + np.sin(th21) * z)
        uP = P @ u
        C1 = uP * u + P[2] * z
        th31 = np.arctan2(P[2] - B1[2], uP - B1 @ u) - th21
        dvec = _e(th11 - p.alpha)
        S2, A2 = p.rail_radius * _e(th12), p.l12 * _e(th12)
        C2 = self._c2(P, th11)
        v = (C2 - A2) @ dvec
        dist = np.hypot(v, P[2])
        th22 = np.arctan2(P[2], v) - np.arccos((dist**2 + p.l22**2 - p.l32**2) / (2 * p.l22 * dist))
        B2 = A2 + p.l22 * (np.cos(th22) * dvec + np.sin(th22) * z)
        th32 = np.arctan2(P[2] - B2[2], v - (B2 - A2) @ dvec) - th22
        return dict(S1=S1, A1=A1, B1=B1, C1=C1, S2=S2, A2=A2, B2=B2, C2=C2, P=P, theta31=th31,
                    theta41=-(th21 + th31), psi2=np.angle(np.exp(1j * (th11 - p.alpha - th12))), theta22=th22,
                    theta32=th32, theta42=-(th22 + th32), u=u, d=dvec)

    def jacobian(self, theta, eps: float = 1e-7) -> np.ndarray:
        """d(P_x, P_y, P_z, yaw)/d(theta11, theta21, theta12) by central differences (yaw of E = theta11)."""
        th = np.asarray(theta, dtype=float)
        h = eps * np.eye(3)
        P = self.forward(np.concatenate([th + h, th - h]))  # the six perturbed postures in one batched call
        J = np.zeros((4, 3))
        J[:3] = ((P[:3] - P[3:]) / (2 * eps)).T
        J[3, 0] = 1.0
        return J

    # ------------------------------------------------------------------ mobility, eqs. 16-19
    def constraint_matrix(self, theta) -> np.ndarray:
        """J_C of eq. (17) in the frame turned by theta11 (x along OA_1): rows act on the end-effector twist
        [w_x, w_y, w_z, v_x, v_y, v_z] with the paper's screw convention v = r_OP x s (eq. 3), so eq. (18)
        J_C [w; v] = 0 says w_x = 0, w_y = 0 and w_z x_P + v_y = 0 (eq. 19)."""
        P = self.forward(theta)
        th11 = np.asarray(theta, float)[..., 0]
        xP = P[..., 0] * np.cos(th11) + P[..., 1] * np.sin(th11)
        J = np.zeros(np.shape(xP) + (3, 6))
        J[..., 0, 0] = 1.0
        J[..., 1, 2] = xP
        J[..., 1, 4] = 1.0
        J[..., 2, 1] = 1.0
        return J

    # ------------------------------------------------------------------ workspace, eqs. 29-36
    def radial_bounds(self) -> tuple[float, float]:
        """(r_P,min, r_P,max) of eq. (32): the XY workspace is the annulus between them."""
        p = self.p
        k = p.le / np.tan(p.alpha / 2)
        r_max = float(np.hypot(p.l12 / np.sin(p.alpha) - k, p.le))
        r_min = float(np.hypot(p.l12 - k, p.le))
        return r_min, r_max

    def z_bounds(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """(Z_P,min, Z_P,max) above the XY points ``xy`` (..., 2) by eqs. (33)-(36); NaN outside the annulus."""
        xy = np.asarray(xy, dtype=float)
        p = self.p
        P0 = np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)
        X, Y = xy[..., 0], xy[..., 1]
        r = np.hypot(X, Y)
        with np.errstate(invalid="ignore", divide="ignore"):
            th11 = np.arctan2(Y, X) - np.arcsin(p.le / r)
            k = p.le / np.sin(p.alpha / 2)
            XQ, YQ = X + k * np.cos(th11 - p.alpha / 2), Y + k * np.sin(th11 - p.alpha / 2)
            c = (YQ * np.cos(th11 - p.alpha) - XQ * np.sin(th11 - p.alpha)) / p.l12
            th12 = -np.arccos(c) + th11 - p.alpha + np.pi / 2
            uAR = r * np.cos(np.arctan2(Y, X) - th11) - p.l11  # eq. 28
            zmax1 = np.sqrt((p.l21 + p.l31) ** 2 - uAR**2)  # eq. 33
            vAS = np.linalg.norm(self._c2(P0, th11)[..., :2] - p.l12 * _e(th12)[..., :2], axis=-1)  # eq. 35
            zmax2 = np.sqrt((p.l22 + p.l32) ** 2 - vAS**2)  # eq. 34
            zmax = np.minimum(zmax1, zmax2)  # eq. 36
        inside = (r >= self.radial_bounds()[0] - 1e-12) & (r <= self.radial_bounds()[1] + 1e-12)
        zmax = np.where(inside, zmax, np.nan)
        return -zmax, zmax

    def in_workspace(self, P) -> np.ndarray:
        """Analytic workspace membership (eqs. 32-36 and the excluded discs about A_1 and A_2 of radii
        |l21 - l31| and |l22 - l32|)."""
        P = np.asarray(P, dtype=float)
        p = self.p
        zmin, zmax = self.z_bounds(P[..., :2])
        th = self.inverse(np.concatenate([P[..., :2], np.zeros(P.shape[:-1] + (1,))], axis=-1))
        th11, th12 = th[..., 0], th[..., 2]
        uAR = np.hypot(P[..., 0], P[..., 1]) * np.cos(np.arctan2(P[..., 1], P[..., 0]) - th11) - p.l11
        vAS = np.linalg.norm(self._c2(P, th11)[..., :2] - p.l12 * _e(th12)[..., :2], axis=-1)
        with np.errstate(invalid="ignore"):
            out1 = np.hypot(uAR, P[..., 2]) >= abs(p.l21 - p.l31)
            out2 = np.hypot(vAS, P[..., 2]) >= abs(p.l22 - p.l32)
            return (P[..., 2] >= zmin - 1e-12) & (P[..., 2] <= zmax + 1e-12) & out1 & out2

    # ------------------------------------------------------------------ statics, eqs. 37-44
    def statics(self, theta, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), gravity: bool = True) -> StaticsResult:
        """Joint forces/moments and active-joint torques holding the external wrench (``force`` at P, ``moment``)
        on the end effector: eqs. (37)-(44) as one 48 x 48 linear system (7 links x 6 equilibrium equations +
        the 6 zero-moment conditions of the passive hinges; unknowns: F and M at the 8 joints)."""
        J = self.joint_positions(theta)
        p = self.p
        g = GRAVITY if gravity else np.zeros(3)
        F_E, M_E = np.asarray(force, float), np.asarray(moment, float)
        idx = {j: 6 * i for i, j in enumerate(JOINTS)}
        A = np.zeros((48, 48))
        b = np.zeros(48)

        def skew(r):
            return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])

        chains = [("SA1", "S1", "A1"), ("AB1", "A1", "B1"), ("BC1", "B1", "C1"),
                  ("SA2", "S2", "A2"), ("AB2", "A2", "B2"), ("BC2", "B2", "C2")]
        row = 0
        for link, i, o in chains:  # eqs. 37-42, moments about the proximal joint i
            m = p.masses[link]
            G = 0.5 * (J[i] + J[o])
            A[row:row + 3, idx[i]:idx[i] + 3] += np.eye(3)
            A[row:row + 3, idx[o]:idx[o] + 3] -= np.eye(3)
            b[row:row + 3] = -m * g
            A[row + 3:row + 6, idx[i] + 3:idx[i] + 6] += np.eye(3)
            A[row + 3:row + 6, idx[o] + 3:idx[o] + 6] -= np.eye(3)
            A[row + 3:row + 6, idx[o]:idx[o] + 3] -= skew(J[o] - J[i])
            b[row + 3:row + 6] = -np.cross(G - J[i], m * g)
            row += 6
        # eq. 43: the end effector, moments about C_1, its weight and the load applied at P
        mE = p.masses["E"]
        A[row:row + 3, idx["C1"]:idx["C1"] + 3] += np.eye(3)
        A[row:row + 3, idx["C2"]:idx["C2"] + 3] += np.eye(3)
        b[row:row + 3] = -(F_E + mE * g)
        A[row + 3:row + 6, idx["C1"] + 3:idx["C1"] + 6] += np.eye(3)
        A[row + 3:row + 6, idx["C2"] + 3:idx["C2"] + 6] += np.eye(3)
        A[row + 3:row + 6, idx["C2"]:idx["C2"] + 3] += skew(J["C2"] - J["C1"])
        b[row + 3:row + 6] = -(M_E + np.cross(J["P"] - J["C1"], F_E + mE * g))
        row += 6
        s1 = np.cross(J["u"], Z_AXIS)  # s_21 = s_31 = s_41
        s2 = np.cross(J["d"], Z_AXIS)  # s_32 = s_42 = s_52
        for jn, axis in (("B1", s1), ("C1", s1), ("A2", Z_AXIS), ("A2", s2), ("B2", s2), ("C2", s2)):  # eq. 44
            A[row, idx[jn] + 3:idx[jn] + 6] = axis
            row += 1
        x = np.linalg.solve(A, b)
        res = A @ x - b
        forces = {j: x[idx[j]:idx[j] + 3].copy() for j in JOINTS}
        moments = {j: x[idx[j] + 3:idx[j] + 6].copy() for j in JOINTS}
        tau = np.array([
            Z_AXIS @ (moments["S1"] + np.cross(J["S1"], forces["S1"])),  # slider 1 about Z through O
            s1 @ moments["A1"],  # A_1 about s_21 (+ raises B_1)
            Z_AXIS @ (moments["S2"] + np.cross(J["S2"], forces["S2"])),
        ])
        residuals = {link: float(np.abs(res[6 * k:6 * k + 6]).max()) for k, link in enumerate(LINKS)}
        return StaticsResult(forces, moments, tau, residuals, n_unknowns=A.shape[1], n_equations=A.shape[0])
