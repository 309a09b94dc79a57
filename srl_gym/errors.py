"""Exception tree of srl-gym: every error the package raises on bad input derives from SRLGymError."""

from __future__ import annotations


class SRLGymError(Exception):
    """Base class of all srl-gym errors."""


class InvalidDesignError(SRLGymError, ValueError):
    """A design vector or structure that cannot be built (names the field, value and allowed range)."""


class ConfigError(SRLGymError, ValueError):
    """A malformed configuration: unknown key, wrong type, missing file, unparsable YAML."""


class PhysicsDivergenceError(SRLGymError, RuntimeError):
    """The MuJoCo simulation produced non-finite state or tripped a divergence warning."""
