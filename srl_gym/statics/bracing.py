"""Parietti & Asada (2014) bracing statics: planar Jacobians (App. A), the load-bearing efficiency (eqs. 6-8),
optimal SRL torques under torque limits (eqs. 12-14) and Table I.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srl_gym.human_motion import G


def planar_jacobian(lengths, a1, a2) -> np.ndarray:
    """3x3 Jacobian of a planar 2-link chain plus a third revolute joint at its end (Parietti App. A):
    rows (x, y, orientation), columns (joint 1, joint 2, joint 3); a1 absolute, a2 relative [rad]."""
    l1, l2 = lengths
    s1, c1, s12, c12 = np.sin(a1), np.cos(a1), np.sin(a1 + a2), np.cos(a1 + a2)
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12, 0.0],
                     [l1 * c1 + l2 * c12, l2 * c12, 0.0],
                     [1.0, 1.0, 1.0]])


def planar_end(lengths, a1, a2) -> np.ndarray:
    """End point of the planar 2-link chain from its base at the origin."""
    l1, l2 = lengths
    return np.array([l1 * np.cos(a1) + l2 * np.cos(a1 + a2), l1 * np.sin(a1) + l2 * np.sin(a1 + a2)])


def load_bearing_efficiency(J_R: np.ndarray, J_E: np.ndarray, W_R=None, W_E=None) -> float:
    """eta_min = lambda_min(B^-1 A), A = J_R W_R J_R^T, B = J_E W_E J_E^T (Parietti eqs. 6-8)."""
    W_R = np.eye(J_R.shape[1]) if W_R is None else W_R
    W_E = np.eye(J_E.shape[1]) if W_E is None else W_E
    A = J_R @ W_R @ J_R.T
    B = J_E @ W_E @ J_E.T
    return float(np.min(np.real(np.linalg.eigvals(np.linalg.solve(B, A)))))


def external_load(mass: float, d_w: float, beta: float, g: float = G) -> np.ndarray:
    """Hip force/moment the legs (and the robot) must produce to hold the torso: (0, m g, m g d_w cos beta)
    (Parietti §III-A; the sign is that of the support, opposite to the gravity load)."""
    return np.array([0.0, mass * g, mass * g * d_w * np.cos(beta)])


def optimal_srl_torques(J_H: np.ndarray, J_R: np.ndarray, F_ext: np.ndarray, tau_max: np.ndarray):
    """SRL torques minimising ||tau_H||^2 = ||J_H^T (F_ext - J_R^-T tau_R)||^2 with |tau_R| <= tau_max
    (Parietti eqs. 12-14): a bounded linear least-squares problem, solved exactly by enumerating which torques sit
    at a limit (the Lagrange cases of App. D, all 3^n of them for n joints; no iterative solver). Returns
    (tau_R, tau_H). Unconstrained optimum: tau_R = J_R^T F_ext (App. B)."""
    A = J_H.T @ np.linalg.inv(J_R.T)
    b = J_H.T @ F_ext
    free = J_R.T @ F_ext
    tau_max = np.asarray(tau_max, float)
    if np.all(np.abs(free) <= tau_max + 1e-12):
        tau_r = free
    else:
        tau_r = bounded_least_squares(A, b, -tau_max, tau_max)
    return tau_r, b - A @ tau_r


def bounded_least_squares(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """argmin ||A x - b||^2 s.t. lo <= x <= hi for a few variables, exactly: for every subset F of free variables and
    every assignment of the others to a bound, the free ones solve the normal equations with the others fixed; the
    best feasible candidate is the optimum (the convex problem's KKT point is among them). One solve per subset."""
    import itertools

    n = len(lo)
    G, c = A.T @ A, A.T @ b
    best, best_f = np.clip(np.zeros(n), lo, hi), np.inf
    for k in range(n + 1):
        for F in itertools.combinations(range(n), k):
            F = list(F)
            X = [i for i in range(n) if i not in F]
            fixed = (np.array(list(itertools.product(*[(lo[i], hi[i]) for i in X])), dtype=float) if X
                     else np.zeros((1, 0)))
            cand = np.empty((len(fixed), n))
            cand[:, X] = fixed
            if F:
                rhs = c[F][:, None] - G[np.ix_(F, X)] @ fixed.T  # (|F|, m)
                cand[:, F] = np.linalg.solve(G[np.ix_(F, F)], rhs).T
                ok = np.all((cand[:, F] >= lo[F] - 1e-12) & (cand[:, F] <= hi[F] + 1e-12), axis=1)
                cand = cand[ok]
            if not len(cand):
                continue
            f = np.sum((cand @ A.T - b) ** 2, axis=1)
            j = int(np.argmin(f))
            if f[j] < best_f - 1e-12 * max(1.0, best_f if np.isfinite(best_f) else 1.0):
                best, best_f = cand[j].copy(), float(f[j])
    return best


def srl_ik_to_point(lengths, base: np.ndarray, target: np.ndarray) -> list[tuple[float, float]]:
    """Both (a1, a2) of a planar 2-link chain with its base at ``base`` reaching ``target`` ([] if out of reach)."""
    l1, l2 = lengths
    d = np.asarray(target, float) - np.asarray(base, float)
    r2 = float(d @ d)
    c2 = (r2 - l1**2 - l2**2) / (2 * l1 * l2)
    if abs(c2) > 1.0:
        return []
    out = []
    for sgn in (1.0, -1.0):
        a2 = sgn * np.arccos(c2)
        a1 = np.arctan2(d[1], d[0]) - np.arctan2(l2 * np.sin(a2), l1 + l2 * np.cos(a2))
        out.append((float(a1), float(a2)))
    return out


@dataclass(frozen=True)
class ParietiModel:
    """The bracing model of Parietti & Asada (2014) (``configs/robots/srl_parietti2014.yaml``)."""

    srl_links: tuple[float, float]
    srl_tau_max: tuple[float, float, float]
    human_links: tuple[float, float]
    d_w: float
    mass_total: float
    mass_human: float
    posture_deg: dict
    g: float = G

    @classmethod
    def load(cls, name: str = "srl_parietti2014") -> ParietiModel:
        from srl_gym.config import load_yaml, resolve_config_path

        d = load_yaml(resolve_config_path(name, "robots"))
        return cls(tuple(d["srl_links"]), tuple(d["srl_tau_max"]), tuple(d["human_links"]), float(d["d_w"]),
                   float(d["mass_total"]), float(d["mass_human"]), dict(d["posture_deg"]), float(d.get("g", G)))

    def posture(self, alpha_1H=None, alpha_2H=None, beta_torso=None) -> tuple[float, float, float]:
        p = self.posture_deg
        return (np.deg2rad(p["alpha_1H"] if alpha_1H is None else alpha_1H),
                np.deg2rad(p["alpha_2H"] if alpha_2H is None else alpha_2H),
                np.deg2rad(p["beta_torso"] if beta_torso is None else beta_torso))

    def hip(self, posture) -> np.ndarray:
        a1, a2, _ = posture
        return planar_end(self.human_links, a1, a2)

    def J_H(self, posture) -> np.ndarray:
        a1, a2, _ = posture
        return planar_jacobian(self.human_links, a1, a2)

    def human_only(self, posture) -> np.ndarray:
        """tau_H = J_H^T F_ext for the human's own weight (Table I, first column)."""
        return self.J_H(posture).T @ external_load(self.mass_human, self.d_w, posture[2], self.g)

    def exoskeleton(self, posture) -> tuple[np.ndarray, np.ndarray]:
        """An exoskeleton on the leg (J_E = J_H) with the SRL's weight and torque limits (ankle 30, knee 40,
        hip 70 N m): it takes over as much of each joint torque as its limit allows. Returns (tau_H, tau_E)."""
        total = self.J_H(posture).T @ external_load(self.mass_total, self.d_w, posture[2], self.g)
        tau_e = np.clip(total, -np.asarray(self.srl_tau_max), np.asarray(self.srl_tau_max))
        return total - tau_e, tau_e

    def brace_at(self, posture, contact: np.ndarray) -> list[dict]:
        """Optimal bracing at one contact point, for each IK branch of the SRL (grounded at the contact,
        its shoulder at the hip): tau_R, tau_H, ||tau_H||^2, ||tau_R||^2, eta."""
        hip = self.hip(posture)
        F = external_load(self.mass_total, self.d_w, posture[2], self.g)
        J_H = self.J_H(posture)
        out = []
        for a1, a2 in srl_ik_to_point(self.srl_links, contact, hip):
            J_R = planar_jacobian(self.srl_links, a1, a2)
            if abs(np.linalg.det(J_R)) < 1e-9:
                continue
            tau_r, tau_h = optimal_srl_torques(J_H, J_R, F, np.asarray(self.srl_tau_max))
            out.append({"contact": np.asarray(contact, float), "angles": (a1, a2), "tau_r": tau_r, "tau_h": tau_h,
                        "tau_h_sq": float(tau_h @ tau_h), "tau_r_sq": float(tau_r @ tau_r),
                        "eta": load_bearing_efficiency(J_R, J_H)})
        return out

    def best_contact(self, posture, candidates: np.ndarray) -> dict | None:
        """Parietti §IV-C: the reachable contact minimising ||tau_H||^2; ties -> least ||tau_R||^2."""
        best = None
        for p in np.atleast_2d(candidates):
            for sol in self.brace_at(posture, p):
                key = (round(sol["tau_h_sq"], 6), sol["tau_r_sq"])
                if best is None or key < (round(best["tau_h_sq"], 6), best["tau_r_sq"]):
                    best = sol
        return best


def floor_contacts(model: ParietiModel, posture, n: int = 401, x_range=(-1.5, 1.5)) -> np.ndarray:
    """Candidate contacts on the floor (y = 0) within the SRL's reach of the hip."""
    xs = np.linspace(*x_range, n)
    pts = np.stack([xs, np.zeros(n)], axis=1)
    reach = sum(model.srl_links)
    return pts[np.linalg.norm(pts - model.hip(posture), axis=1) <= reach]


def parietti_table1(model: ParietiModel | None = None) -> dict:
    """Table I of Parietti & Asada (2014) recomputed: human only, with an exoskeleton, with the SRL braced
    on the best floor contact."""
    from srl_gym.config import load_yaml, resolve_config_path

    m = model or ParietiModel.load()
    paper = load_yaml(resolve_config_path("srl_parietti2014", "robots"))["paper_table1"]
    post = m.posture()
    h = m.human_only(post)
    e, tau_e = m.exoskeleton(post)
    best = m.best_contact(post, floor_contacts(m, post))

    def entry(tau, key, **extra):
        return {"tau_h": [float(v) for v in tau], "tau_h_sq_norm": float(tau @ tau),
                "paper_tau_h": paper[key]["tau_h"], "paper_tau_h_sq_norm": paper[key]["tau_h_sq_norm"], **extra}

    return {
        "human_only": entry(h, "human_only"),
        "exoskeleton": entry(e, "exoskeleton", tau_e=[float(v) for v in tau_e]),
        "srl": entry(best["tau_h"], "srl", contact=[float(v) for v in best["contact"]],
                     tau_r=[float(v) for v in best["tau_r"]],
                     srl_angles_deg=[float(np.rad2deg(a)) for a in best["angles"]], eta=best["eta"]),
        "hip": [float(v) for v in m.hip(post)],
    }
