"""The SRL design vector x = (l1, l2, l3, l4, c) of Huo et al. (2025), eq. (3), with its bounds."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from srl_gym.errors import InvalidDesignError

#: Names of the five design variables, in vector order.
DESIGN_FIELDS: tuple[str, ...] = ("l1", "l2", "l3", "l4", "c")
#: Lower bounds LB of Huo eq. (3): links >= 0.1 m (manufacturing), c >= -0.5 m.
DESIGN_LB = np.array([0.1, 0.1, 0.1, 0.1, -0.5])
#: Upper bounds UB of Huo eq. (3): links <= 0.6 m (half a leg), c <= 0.5 m.
DESIGN_UB = np.array([0.6, 0.6, 0.6, 0.6, 0.5])
DESIGN_LB.setflags(write=False)
DESIGN_UB.setflags(write=False)


@dataclass(frozen=True)
class SRLDesign:
    """Parametric design of the 4-DoF waist-mounted SRL (Huo eq. 3).

    ``link_lengths`` = (l1, l2, l3, l4) in metres, from the waist pivot (q1) to the end effector;
    ``c`` = horizontal offset in metres of the lower-limb ground contact from the human's feet
    (positive = forward), the STS fixed point of Huo §II-B-2.
    Values are validated against ``LB``/``UB``; every violation raises :class:`InvalidDesignError`
    naming the field, the value and the bound.
    """

    link_lengths: tuple[float, float, float, float]
    c: float = 0.0

    LB = DESIGN_LB
    UB = DESIGN_UB
    FIELDS = DESIGN_FIELDS

    def __post_init__(self) -> None:
        lengths = self.link_lengths
        if isinstance(lengths, (str, bytes)) or not isinstance(lengths, Sequence | np.ndarray):
            raise InvalidDesignError(
                f"link_lengths must be a sequence of 4 numbers (l1..l4 in m), got {lengths!r}"
            )
        if len(lengths) != 4:
            raise InvalidDesignError(
                f"link_lengths must have 4 entries (l1..l4 in m), got {len(lengths)}: {list(lengths)!r}"
            )
        values = [*lengths, self.c]
        checked = [
            _check_value(name, v, lo, hi) for name, v, lo, hi in zip(DESIGN_FIELDS, values, DESIGN_LB, DESIGN_UB)
        ]
        object.__setattr__(self, "link_lengths", tuple(checked[:4]))
        object.__setattr__(self, "c", checked[4])

    # ------------------------------------------------------------------ constructors / views
    @classmethod
    def from_vector(cls, x: Sequence[float] | np.ndarray) -> SRLDesign:
        """Design from the 5-vector (l1, l2, l3, l4, c) of Huo eq. (3)."""
        if isinstance(x, (str, bytes)):
            raise InvalidDesignError(f"design vector must be 5 numbers (l1, l2, l3, l4, c), got {x!r}")
        arr = np.asarray(x, dtype=object).ravel() if not isinstance(x, np.ndarray) else x.ravel()
        if arr.shape[0] != 5:
            raise InvalidDesignError(
                f"design vector must have 5 entries (l1, l2, l3, l4, c), got {arr.shape[0]}: {list(arr)!r}"
            )
        return cls(link_lengths=tuple(arr[:4]), c=arr[4])

    @classmethod
    def preset(cls, name: str) -> SRLDesign:
        """Named design from :data:`PRESETS` (e.g. ``"huo2025_optimal"``)."""
        try:
            return PRESETS[name]
        except KeyError:
            import difflib

            hint = difflib.get_close_matches(name, list(PRESETS), n=1)
            extra = f"; did you mean {hint[0]!r}?" if hint else ""
            raise InvalidDesignError(
                f"unknown design preset {name!r}{extra} (available: {', '.join(PRESETS)})"
            ) from None

    @classmethod
    def coerce(cls, design: SRLDesign | str | Sequence[float] | np.ndarray | None) -> SRLDesign:
        """Accept a design, a preset name or a 5-vector (``None`` = the default preset)."""
        if design is None:
            return PRESETS[DEFAULT_PRESET]
        if isinstance(design, SRLDesign):
            return design
        if isinstance(design, str):
            return cls.preset(design)
        return cls.from_vector(design)

    def to_vector(self) -> np.ndarray:
        """The 5-vector (l1, l2, l3, l4, c) as a new float array."""
        return np.array([*self.link_lengths, self.c], dtype=float)

    @property
    def total_length(self) -> float:
        """l1 + l2 + l3 + l4 [m]."""
        return float(sum(self.link_lengths))

    def as_dict(self) -> dict[str, float]:
        return dict(zip(DESIGN_FIELDS, self.to_vector().tolist()))

    def __str__(self) -> str:
        ls = ", ".join(f"{v:.3f}" for v in self.link_lengths)
        return f"SRLDesign(l=[{ls}] m, c={self.c:.3f} m)"


def _check_value(name: str, value: object, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidDesignError(f"design field {name} must be a number in [{lo}, {hi}] m, got {value!r}")
    v = float(value)
    if math.isnan(v):
        raise InvalidDesignError(f"design field {name} is NaN; allowed range [{lo}, {hi}] m")
    if math.isinf(v):
        raise InvalidDesignError(f"design field {name} is {v}; allowed range [{lo}, {hi}] m")
    if name != "c" and v <= 0:
        raise InvalidDesignError(
            f"design field {name} = {v} m is not a positive length; allowed range [{lo}, {hi}] m"
        )
    if v < lo:
        raise InvalidDesignError(f"design field {name} = {v} m is below its lower bound {lo} m (range [{lo}, {hi}])")
    if v > hi:
        raise InvalidDesignError(f"design field {name} = {v} m is above its upper bound {hi} m (range [{lo}, {hi}])")
    return v


def validate_design_array(X: np.ndarray) -> np.ndarray:
    """Check a population of design vectors, shape (n, 5) (or (5,)), returning a float (n, 5) copy.

    The vectorised counterpart of :class:`SRLDesign` validation, for problems evaluating a population.
    """
    arr = np.array(X, dtype=float, copy=True)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 5:
        raise InvalidDesignError(f"design population must have shape (n, 5) (l1, l2, l3, l4, c), got {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < DESIGN_LB) | (arr > DESIGN_UB)
    if bad.any():
        i, j = map(int, np.argwhere(bad)[0])
        _check_value(DESIGN_FIELDS[j], arr[i, j], DESIGN_LB[j], DESIGN_UB[j])
    return arr


DEFAULT_PRESET = "huo2025_optimal"
#: Named designs: the optimum reported by Huo §III and the pre-optimisation baseline they compare with.
PRESETS: MappingProxyType[str, SRLDesign] = MappingProxyType(
    {
        "huo2025_optimal": SRLDesign(link_lengths=(0.10, 0.40, 0.29, 0.21), c=0.19),
        "huo2025_baseline": SRLDesign(link_lengths=(0.25, 0.25, 0.25, 0.25), c=0.0),
    }
)
