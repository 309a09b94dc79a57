"""Monte-Carlo workspaces (Huo eqs. 7-9): SRL upper-limb mode, SRL lower-limb mode (reduced by the
floor), the human hand W_h and the cane tip W_c, all in the standing human's pelvis frame.

Common random numbers: one seed gives every workspace its own independent stream
(``np.random.default_rng([seed, stream])``), and the SRL joint samples are the same for every design of
a study, so design-to-design differences are not sampling noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srl_gym.design import validate_design_array
from srl_gym.human import SIDE_SUFFIX, Human, Side
from srl_gym.kinematics import Chain, forward_kinematics, human_arm_chain, joint_heights, srl_chain
from srl_gym.robot import Mode, SRLStructure

#: Stream ids of :func:`sample_stream` (fixed so that results do not depend on call order).
STREAMS = {"srl_upper": 1, "srl_lower": 2, "human_hand": 3, "cane": 4}


def sample_stream(seed: int, name: str) -> np.random.Generator:
    """Independent generator for workspace ``name`` derived from one study ``seed``."""
    return np.random.default_rng([int(seed), STREAMS[name]])


def uniform_joint_samples(lower: np.ndarray, upper: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """n joint vectors uniform in the box [lower, upper], shape (n, J)."""
    return rng.uniform(lower, upper, size=(n, len(lower)))


def floor_height(human: Human) -> float:
    """Height of the floor in the standing human's pelvis frame [m]."""
    return -human.pelvis_height


@dataclass(frozen=True)
class SRLWorkspace:
    """SRL workspace points per design; ``reachable[d]`` flags the samples kept by the floor rule."""

    mode: Mode
    points: np.ndarray  # (D, N, 3) every sample's tool point, pelvis frame
    reachable: np.ndarray  # (D, N) bool

    def design_points(self, d: int) -> np.ndarray:
        """Reachable points of design ``d``, shape (n_d, 3)."""
        return self.points[d, self.reachable[d]]


def srl_workspace(
    X: np.ndarray,
    structure: SRLStructure,
    human: Human,
    mode: Mode,
    n_samples: int = 10_000,
    seed: int = 0,
    floor: bool = True,
) -> SRLWorkspace:
    """Tool points of the SRL for designs ``X`` (D, 5) over uniform joint samples (Huo eq. 7).

    Reduction rule (Huo Fig. 9, "unreachable due to constraints"): with ``floor`` a sample is
    unreachable if any joint centre or the end effector (tool point minus the foot radius in lower-limb
    mode) lies below the floor; the limb cannot pass through the ground it stands on. In lower-limb
    mode only q2, q3 move (q1, q4 locked), so the points lie in one sagittal plane.
    """
    X = validate_design_array(X)
    chain = srl_chain(X, structure, human, mode)
    rng = sample_stream(seed, "srl_upper" if mode == "upper" else "srl_lower")
    theta = uniform_joint_samples(chain.lower, chain.upper, n_samples, rng)
    pts = forward_kinematics(chain, theta)
    reachable = np.ones(pts.shape[:2], dtype=bool)
    if floor:
        z0 = floor_height(human)
        ee = structure.end_effectors[structure.mode(mode).end_effector]
        reachable &= pts[..., 2] - ee.contact_offset >= z0
        reachable &= _joint_heights_above(chain, theta, z0)
    return SRLWorkspace(mode, pts, reachable)


def _joint_heights_above(chain: Chain, theta: np.ndarray, z0: float) -> np.ndarray:
    """True where every joint axis point of ``chain`` lies at or above height ``z0``, shape (D, N)."""
    return np.all(joint_heights(chain, theta)[..., :-1] >= z0, axis=-1)


def human_hand_workspace(
    human: Human, n_samples: int = 10_000, seed: int = 0, side: Side = "right", include_trunk: bool = False
) -> np.ndarray:
    """W_h (Huo eq. 8): grip-point positions over the arm's ranges of motion, shape (N, 3)."""
    chain = human_arm_chain(human, side, include_trunk)
    theta = uniform_joint_samples(chain.lower, chain.upper, n_samples, sample_stream(seed, "human_hand"))
    return forward_kinematics(chain, theta)[0]


@dataclass(frozen=True)
class CaneModel:
    """A single-point cane in the hand (Huo eq. 9), kept plumb by the wrist as in normal cane use.

    Its length is the grip height above the floor in the fitting posture (shoulder neutral, elbow
    flexed ``elbow_fit`` rad: the clinical rule puts the handle at wrist level with 15-30 deg of elbow
    flexion); the tip is that length straight below the grip. Cane use moves the shoulder and elbow in
    flexion within the given ranges [rad].
    """

    elbow_fit: float
    shoulder_flex_range: tuple[float, float]
    elbow_flex_range: tuple[float, float]

    def length(self, human: Human, side: Side = "right") -> float:
        """Cane length from the fitting rule [m]."""
        arm = human_arm_chain(human, side)
        fit = np.zeros((1, arm.n_joints))
        fit[0, arm.names.index("elbow_flex" + SIDE_SUFFIX[side])] = self.elbow_fit
        return float(forward_kinematics(arm, fit)[0, 0, 2] - floor_height(human))


def cane_workspace(
    human: Human, cane: CaneModel, n_samples: int = 10_000, seed: int = 0, side: Side = "right", floor: bool = True
) -> np.ndarray:
    """W_c (Huo eq. 9): cane-tip positions over the shoulder/elbow flexion ranges of cane use, (n, 3).

    The arm moves in the sagittal plane and the tip hangs a cane length below the grip; tips below the
    floor are removed (the tip supports the body on the floor and cannot pass through it).
    """
    s = SIDE_SUFFIX[side]
    arm = human_arm_chain(human, side)
    idx = [arm.names.index(f"shoulder_flex{s}"), arm.names.index(f"elbow_flex{s}")]
    theta = np.zeros((n_samples, arm.n_joints))
    lo = np.array([cane.shoulder_flex_range[0], cane.elbow_flex_range[0]])
    hi = np.array([cane.shoulder_flex_range[1], cane.elbow_flex_range[1]])
    theta[:, idx] = uniform_joint_samples(lo, hi, n_samples, sample_stream(seed, "cane"))
    tips = forward_kinematics(arm, theta)[0] - np.array([0.0, 0.0, cane.length(human, side)])
    if floor:
        tips = tips[tips[:, 2] >= floor_height(human) - 1e-12]
    return tips


def sagittal(points: np.ndarray) -> np.ndarray:
    """(x, z) coordinates of pelvis-frame points: the sagittal plane of the lower-limb comparison."""
    p = np.asarray(points)
    return p[..., [0, 2]]
