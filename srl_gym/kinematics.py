"""Batched product-of-exponentials kinematics (Huo eqs. 5-7) for the SRL and the human limbs.

A :class:`Chain` holds, per design, the revolute joints' unit axes ``omega`` and a point ``point`` on
each axis at the zero configuration (the twist of Huo eq. 6 is ``xi = (-omega x point, omega)``) and
the tool frame ``g_st(0)``. Arrays carry a leading design axis: ``omega`` (D, J, 3), joint angles
(D, N, J) or (N, J) broadcast over designs, results (D, N, ...). Pure numpy, no per-sample loop.

Forward kinematics of a point never forms 4x4 matrices: ``g_st(theta) p0 = e^{xi_1 theta_1}(... e^{xi_J
theta_J}(p0))``, so the point is rotated about each joint axis, distal joint first (Rodrigues).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srl_gym.design import SRLDesign, validate_design_array
from srl_gym.human import SIDE_SUFFIX, Human, Side
from srl_gym.robot import Mode, SRLStructure


@dataclass(frozen=True)
class Chain:
    """Serial chain of revolute joints in PoE form, batched over D designs.

    ``omega``, ``point``: (D, J, 3) axes / axis points at the zero configuration, base frame.
    ``tool``: (D, 3) tool point at zero; ``tool_rotation``: (D, 3, 3) tool orientation at zero.
    ``lower``/``upper``: (J,) joint limits [rad]. ``names``: joint names.
    """

    names: tuple[str, ...]
    omega: np.ndarray
    point: np.ndarray
    tool: np.ndarray
    tool_rotation: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def n_designs(self) -> int:
        return self.omega.shape[0]

    @property
    def n_joints(self) -> int:
        return self.omega.shape[1]

    def twists(self) -> np.ndarray:
        """Unit twists xi_i = (-omega_i x q_i, omega_i) of Huo eq. (6), shape (D, J, 6)."""
        v = -np.cross(self.omega, self.point)
        return np.concatenate([v, self.omega], axis=-1)

    def lock(self, angles: dict[int, float]) -> Chain:
        """Chain with joints ``index -> angle [rad]`` fixed (e.g. q1, q4 in the SRL's lower-limb mode).

        Moving the fixed factor e^{xi_k a} to the right conjugates every distal twist and the tool by it.
        """
        omega, point = self.omega.copy(), self.point.copy()
        tool, tool_rot = self.tool.copy(), self.tool_rotation.copy()
        for k in sorted(angles, reverse=True):
            a = float(angles[k])
            w, q = omega[:, k], point[:, k]
            c, s = np.cos(a), np.sin(a)
            Rk = rotation_matrix(w, np.full(w.shape[0], a))  # (D, 3, 3)
            omega[:, k + 1 :] = _rotate(omega[:, k + 1 :], w[:, None], c, s)
            point[:, k + 1 :] = q[:, None] + _rotate(point[:, k + 1 :] - q[:, None], w[:, None], c, s)
            tool = q + _rotate(tool - q, w, c, s)
            tool_rot = Rk @ tool_rot
        keep = [i for i in range(self.n_joints) if i not in angles]
        return Chain(
            tuple(self.names[i] for i in keep), omega[:, keep], point[:, keep], tool, tool_rot,
            self.lower[keep], self.upper[keep],
        )

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Uniform joint samples within the limits, shape (n, J) (for Monte-Carlo workspaces)."""
        return rng.uniform(self.lower, self.upper, size=(n, self.n_joints))


# ---------------------------------------------------------------------------------- primitives
def _rotate(v: np.ndarray, w: np.ndarray, c, s) -> np.ndarray:
    """Rodrigues rotation of vectors ``v`` about unit axes ``w`` by angle with cos ``c``, sin ``s``."""
    c = np.asarray(c)[..., None]
    s = np.asarray(s)[..., None]
    cross = np.stack(
        [w[..., 1] * v[..., 2] - w[..., 2] * v[..., 1],
         w[..., 2] * v[..., 0] - w[..., 0] * v[..., 2],
         w[..., 0] * v[..., 1] - w[..., 1] * v[..., 0]],
        axis=-1,
    )
    dot = np.sum(w * v, axis=-1, keepdims=True)
    return v * c + cross * s + w * dot * (1.0 - c)


def rotation_matrix(omega: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """e^{[omega] theta} for unit axes (..., 3) and angles (...), shape (..., 3, 3) (Rodrigues)."""
    w = np.asarray(omega, float)
    t = np.asarray(theta, float)
    K = np.zeros(w.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -w[..., 2], w[..., 1]
    K[..., 1, 0], K[..., 1, 2] = w[..., 2], -w[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -w[..., 1], w[..., 0]
    s, c = np.sin(t)[..., None, None], np.cos(t)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def _theta(chain: Chain, theta: np.ndarray) -> np.ndarray:
    th = np.asarray(theta, dtype=float)
    if th.ndim == 2:
        th = th[None]
    if th.ndim != 3 or th.shape[-1] != chain.n_joints:
        raise ValueError(
            f"joint angles must have shape (N, {chain.n_joints}) or (D, N, {chain.n_joints}), got {np.shape(theta)}"
        )
    if th.shape[0] not in (1, chain.n_designs) and chain.n_designs != 1:
        raise ValueError(f"joint angles for {th.shape[0]} designs given to a chain of {chain.n_designs} designs")
    return th


def _apply_chain(chain: Chain, th: np.ndarray, p: np.ndarray, upto: int) -> np.ndarray:
    """Apply e^{xi_1 th_1} ... e^{xi_upto th_upto} to points ``p`` (D', N, 3)."""
    c, s = np.cos(th), np.sin(th)
    for i in range(upto - 1, -1, -1):
        w = chain.omega[:, None, i]  # (D, 1, 3)
        q = chain.point[:, None, i]
        p = q + _rotate(p - q, w, c[..., i], s[..., i])
    return p


# ---------------------------------------------------------------------------------- kinematics
def forward_kinematics(chain: Chain, theta: np.ndarray) -> np.ndarray:
    """Tool-point positions g_st(theta) p_tool (Huo eqs. 5, 7), shape (D, N, 3).

    When every design shares the joint axes and the samples (common random numbers, the design-study
    case) the PoE is linear in the design-dependent points: with C_i = R_1 ... R_i,
    g(theta) p0 = C_J p0 + sum_i (C_{i-1} - C_i) q_i, so all designs are one matrix product.
    """
    th = _theta(chain, theta)
    if th.shape[0] == 1 and _shared_axes(chain):
        return _fk_shared_axes(chain, th[0])
    D = max(chain.n_designs, th.shape[0])
    p = np.broadcast_to(chain.tool[:, None, :], (D, th.shape[1], 3))
    return _apply_chain(chain, th, p, chain.n_joints)


def _shared_axes(chain: Chain) -> bool:
    return chain.n_designs == 1 or bool(np.all(chain.omega == chain.omega[:1]))


def _cumulative_rotations(chain: Chain, th: np.ndarray) -> list[np.ndarray]:
    """C_0 = I, C_i = R_1 ... R_i for shared axes and samples ``th`` (N, J): J + 1 arrays (N, 3, 3)."""
    C = [np.broadcast_to(np.eye(3), (th.shape[0], 3, 3))]
    for i in range(th.shape[1]):
        C.append(C[-1] @ rotation_matrix(chain.omega[0, i], th[:, i]))
    return C


def _point_map(C: list[np.ndarray], k: int, rows: slice) -> np.ndarray:
    """Matrix taking the stacked points (q_1, ..., q_k) to g_{1..k-1}(theta) q_k, shape (N, r, 3k).

    g_{1..k-1} q_k = C_{k-1} q_k + sum_{i<k} (C_{i-1} - C_i) q_i (the PoE is affine in the axis points).
    """
    blocks = [C[i][:, rows] - C[i + 1][:, rows] for i in range(k - 1)] + [C[k - 1][:, rows]]
    return np.concatenate(blocks, axis=-1)


def _fk_shared_axes(chain: Chain, th: np.ndarray) -> np.ndarray:
    """FK for designs sharing axes and samples ``th`` (N, J): one (D, 3J+3) x (3J+3, 3N) product."""
    N, J = th.shape
    A = _point_map(_cumulative_rotations(chain, th), J + 1, slice(None))  # (N, 3, 3(J+1))
    Q = np.concatenate([chain.point, chain.tool[:, None]], axis=1).reshape(chain.n_designs, 3 * (J + 1))
    return (Q @ A.reshape(N * 3, 3 * (J + 1)).T).reshape(chain.n_designs, N, 3)


def joint_heights(chain: Chain, theta: np.ndarray) -> np.ndarray:
    """z of every joint axis point and of the tool at ``theta``, shape (D, N, J + 1).

    With shared axes and samples this is J + 1 small matrix products (no (D, N, J, 3) temporaries).
    """
    th = _theta(chain, theta)
    if not (th.shape[0] == 1 and _shared_axes(chain)):
        return joint_positions(chain, th)[..., 2]
    N, J = th.shape[1], chain.n_joints
    C = _cumulative_rotations(chain, th[0])
    pts = np.concatenate([chain.point, chain.tool[:, None]], axis=1)  # (D, J + 1, 3)
    out = np.empty((chain.n_designs, N, J + 1))
    for k in range(1, J + 2):
        A = _point_map(C, k, slice(2, 3))[:, 0]  # (N, 3k)
        out[:, :, k - 1] = pts[:, :k].reshape(chain.n_designs, 3 * k) @ A.T
    return out


def _rotation3(w: np.ndarray, angle: float) -> np.ndarray:
    """e^{[w] angle} (3, 3) of one unit axis (Rodrigues, scalar arithmetic)."""
    x, y, z = w.tolist()
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    return np.array([[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
                     [x * y * v + z * s, c + y * y * v, y * z * v - x * s],
                     [x * z * v - y * s, y * z * v + x * s, c + z * z * v]])


def single_pose(chain: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint axis points and tool point (J + 1, 3) and current axes omega'_i (J, 3) of a one-design chain at one
    posture ``q`` (J,): the values of `joint_positions` and `current_axes` for that posture, in one pass (the
    scripted controllers' IK and the ``ee_delta`` Jacobian call this every step). The PoE (Huo eqs. 5, 7) is
    accumulated as one rigid map p -> C_i p + t_i with C_i = C_{i-1} R_i and t_i = t_{i-1} + (C_{i-1} - C_i) q_i
    (R_i = e^{[omega_i] theta_i} about the axis through q_i), so joint i sits at C_{i-1} q_i + t_{i-1} and turns about
    C_{i-1} omega_i."""
    if chain.n_designs != 1:
        raise ValueError(f"single_pose takes a chain of one design, got {chain.n_designs}")
    J = chain.n_joints
    th = np.asarray(q, dtype=float).reshape(-1)
    if th.shape != (J,):
        raise ValueError(f"joint angles must have shape ({J},), got {np.shape(q)}")
    om, pt = chain.omega[0], chain.point[0]
    C, t = np.eye(3), np.zeros(3)
    pos, axes = np.empty((J + 1, 3)), np.empty((J, 3))
    for i, angle in enumerate(th.tolist()):
        axes[i] = C @ om[i]
        pos[i] = C @ pt[i] + t
        Cn = C @ _rotation3(om[i], angle)
        t = t + (C - Cn) @ pt[i]
        C = Cn
    pos[J] = C @ chain.tool[0] + t
    return pos, axes


def _one_posture(chain: Chain, th: np.ndarray) -> bool:
    return th.shape[0] == 1 and th.shape[1] == 1 and chain.n_designs == 1


def joint_positions(chain: Chain, theta: np.ndarray) -> np.ndarray:
    """Positions of every joint axis point and the tool, shape (D, N, J + 1, 3)."""
    th = _theta(chain, theta)
    if _one_posture(chain, th):
        return single_pose(chain, th[0, 0])[0][None, None]
    D = max(chain.n_designs, th.shape[0])
    out = np.empty((D, th.shape[1], chain.n_joints + 1, 3))
    for k in range(chain.n_joints):
        p0 = np.broadcast_to(chain.point[:, None, k], (D, th.shape[1], 3))
        out[:, :, k] = _apply_chain(chain, th, p0, k)
    out[:, :, -1] = forward_kinematics(chain, th)
    return out


def current_axes(chain: Chain, theta: np.ndarray) -> np.ndarray:
    """Joint axes omega'_i = R_{1..i-1} omega_i at ``theta``, shape (D, N, J, 3)."""
    th = _theta(chain, theta)
    if _one_posture(chain, th):
        return single_pose(chain, th[0, 0])[1][None, None]
    D = max(chain.n_designs, th.shape[0])
    c, s = np.cos(th), np.sin(th)
    out = np.empty((D, th.shape[1], chain.n_joints, 3))
    for k in range(chain.n_joints):
        w = np.broadcast_to(chain.omega[:, None, k], (D, th.shape[1], 3))
        for i in range(k - 1, -1, -1):
            w = _rotate(w, chain.omega[:, None, i], c[..., i], s[..., i])
        out[:, :, k] = w
    return out


def space_jacobian(chain: Chain, theta: np.ndarray) -> np.ndarray:
    """Spatial manipulator Jacobian J_s = [xi'_1 ... xi'_J] (Murray et al. 1994, eq. 3.54), (D, N, 6, J).

    Column i is the twist of joint i at ``theta``: (-omega'_i x q'_i, omega'_i).
    """
    w = current_axes(chain, theta)
    q = joint_positions(chain, theta)[:, :, :-1]
    v = -np.cross(w, q)
    return np.concatenate([v, w], axis=-1).swapaxes(-1, -2)


def point_jacobian(chain: Chain, theta: np.ndarray) -> np.ndarray:
    """End-point (tool position) Jacobian dp/dtheta, columns omega'_i x (p - q'_i), shape (D, N, 3, J)."""
    th = _theta(chain, theta)
    if _one_posture(chain, th):
        jp, w = single_pose(chain, th[0, 0])
        return np.cross(w, jp[-1] - jp[:-1]).T[None, None]
    w = current_axes(chain, theta)
    jp = joint_positions(chain, theta)
    p = jp[:, :, -1:, :]
    return np.cross(w, p - jp[:, :, :-1]).swapaxes(-1, -2)


def forward_kinematics_se3(chain: Chain, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full tool pose g_st(theta) = prod e^{xi_i theta_i} g_st(0): rotations (D, N, 3, 3), positions (D, N, 3)."""
    th = _theta(chain, theta)
    D = max(chain.n_designs, th.shape[0])
    R = np.broadcast_to(np.eye(3), (D, th.shape[1], 3, 3))
    for i in range(chain.n_joints):
        Ri = rotation_matrix(chain.omega[:, None, i], th[..., i])
        R = R @ Ri
    R = R @ chain.tool_rotation[:, None]
    return R, forward_kinematics(chain, th)


def transform_points(p: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Express points given in a base frame in the world: ``R p + t`` (batched over leading axes)."""
    return np.einsum("ij,...j->...i", np.asarray(rotation), p) + np.asarray(translation)


# ---------------------------------------------------------------------------------- chain builders
def srl_chain(
    designs: SRLDesign | np.ndarray | list,
    structure: SRLStructure,
    human: Human,
    mode: Mode = "upper",
    side: Side | None = None,
) -> Chain:
    """SRL chain in the human's pelvis frame for one design or a population (D, 5) of designs.

    Zero configuration: links hang along -z from the q1 pivot; joint i sits at l_1 + ... + l_{i-1}
    below it and the tool point at l_1 + ... + l_4. ``mode="lower"`` locks q1 and q4 (Huo §II-A-2b).
    """
    if isinstance(designs, SRLDesign):
        X = designs.to_vector()[None]
    else:
        X = validate_design_array(np.asarray(designs, dtype=float))
    side = side or human.config.impaired_side
    D = X.shape[0]
    L = X[:, :4]
    base = structure.mount_position(human, side)
    axes = structure.axes(side)
    depth = np.concatenate([np.zeros((D, 1)), np.cumsum(L, axis=1)], axis=1)  # (D, 5)
    down = np.array([0.0, 0.0, -1.0])
    points = base + depth[:, :4, None] * down  # (D, 4, 3)
    tool = base + depth[:, 4, None] * down
    rng = structure.joint_ranges()
    chain = Chain(
        structure.joint_names, np.broadcast_to(axes, (D, 4, 3)).copy(), points, tool,
        np.broadcast_to(np.eye(3), (D, 3, 3)).copy(), rng[:, 0].copy(), rng[:, 1].copy(),
    )
    locked = structure.locked(mode)
    return chain.lock(locked) if locked else chain


def expand_locked(structure: SRLStructure, mode: Mode, theta_free: np.ndarray) -> np.ndarray:
    """All four joint angles (..., 4) from the free joints' angles of ``mode`` (locked ones inserted)."""
    th = np.asarray(theta_free, dtype=float)
    free = structure.free_joints(mode)
    if th.shape[-1] != len(free):
        raise ValueError(f"mode {mode!r} has {len(free)} free joints, got angles of shape {th.shape}")
    full = np.empty(th.shape[:-1] + (4,))
    for i, a in structure.locked(mode).items():
        full[..., i] = a
    full[..., list(free)] = th
    return full


def _human_chain(human: Human, joint_names: tuple[str, ...], tool: np.ndarray) -> Chain:
    omega = np.stack([human.joints[j].axis for j in joint_names])
    point = np.stack([human.segment_origin(human.joints[j].segment) for j in joint_names])
    rng = np.stack([human.joints[j].range for j in joint_names])
    return Chain(joint_names, omega[None], point[None], np.asarray(tool, float)[None], np.eye(3)[None],
                 rng[:, 0].copy(), rng[:, 1].copy())


def human_arm_chain(human: Human, side: Side = "right", include_trunk: bool = False) -> Chain:
    """Arm chain (shoulder flex/abd/rot, elbow, wrist) to the grip point, in the pelvis frame.

    With ``include_trunk`` the three lumbar joints come first (the trunk bending of Huo's grasping task).
    """
    names = human.chain_joints("arm", side)
    if include_trunk:
        names = human.chain_joints("trunk") + names
    return _human_chain(human, names, human.landmarks["hand" + SIDE_SUFFIX[side]])


def human_leg_chain(human: Human, side: Side = "right") -> Chain:
    """Leg chain (hip flex/abd, knee, ankle) to the sole point under the ankle, in the pelvis frame."""
    return _human_chain(human, human.chain_joints("leg", side), human.landmarks["foot" + SIDE_SUFFIX[side]])


def srl_lower_ik(
    designs: SRLDesign | np.ndarray | list,
    structure: SRLStructure,
    human: Human,
    target: np.ndarray,
    branch: int = -1,
    side: Side | None = None,
    limits: bool = True,
) -> np.ndarray:
    """(q2, q3) placing the lower-limb-mode tool point on ``target`` (pelvis frame), per design.

    In lower-limb mode q2 and q3 share one axis (the sagittal plane of Huo §II-A-2b), so this is planar
    two-link inverse kinematics about q2 with links |q3 - q2| = l2 and |tool - q3| = l3 + l4.
    ``branch = -1`` bends q3 negative (the "knee" points forward, as a human knee), ``+1`` the other way.
    ``target`` is (3,) or (D, 3). Unreachable targets (too far, too near, off the plane, outside the
    joint ranges unless ``limits=False``) give NaN rows.
    """
    if branch not in (-1, 1):
        raise ValueError(f"branch must be -1 or +1, got {branch!r}")
    chain = srl_chain(designs, structure, human, "lower", side)
    if chain.n_joints != 2:
        raise ValueError("srl_lower_ik needs a lower-limb mode with exactly two free joints (q2, q3)")
    w = chain.omega[:, 0]
    if not np.allclose(np.abs(np.sum(w * chain.omega[:, 1], axis=-1)), 1.0, atol=1e-9):
        raise ValueError("q2 and q3 axes are not parallel in lower-limb mode; planar IK does not apply")
    q2, q3, tool = chain.point[:, 0], chain.point[:, 1], chain.tool
    tgt = np.broadcast_to(np.asarray(target, dtype=float), q2.shape)
    # In-plane basis: e1 along the first link at zero, e2 = w x e1 (direction of positive rotation).
    link_a = q3 - q2
    a = np.linalg.norm(link_a, axis=-1)
    e1 = link_a / a[:, None]
    e2 = np.cross(w, e1)
    t = tool - q3
    b_vec = np.stack([np.sum(t * e1, -1), np.sum(t * e2, -1)], -1)
    b = np.linalg.norm(b_vec, axis=-1)
    phi = np.arctan2(b_vec[:, 1], b_vec[:, 0])
    d = tgt - q2
    off_plane = np.sum(d * w, -1) - np.sum(t * w, -1)
    d1, d2 = np.sum(d * e1, -1), np.sum(d * e2, -1)
    cos3 = (d1**2 + d2**2 - a**2 - b**2) / (2 * a * b)
    with np.errstate(invalid="ignore"):
        th3p = branch * np.arccos(cos3)
    th2 = np.arctan2(d2, d1) - np.arctan2(b * np.sin(th3p), a + b * np.cos(th3p))
    th3 = th3p - phi
    th2 = (th2 + np.pi) % (2 * np.pi) - np.pi
    out = np.stack([th2, th3], axis=-1)
    bad = (np.abs(cos3) > 1) | (np.abs(off_plane) > 1e-9)
    if limits:
        bad |= np.any((out < chain.lower) | (out > chain.upper), -1)
    out[bad] = np.nan
    return out
