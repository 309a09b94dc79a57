"""srl-gym: Gymnasium/MuJoCo environments, static design metrics and design-optimisation studies for
supernumerary robotic limbs (SRLs) and related wearable assistive robots.

Importing the package is cheap: MuJoCo models are only built when asked for.
"""

from __future__ import annotations

from srl_gym.design import SRLDesign
from srl_gym.errors import ConfigError, InvalidDesignError, PhysicsDivergenceError, SRLGymError

__version__ = "0.1.0"

from srl_gym.registration import register_envs  # noqa: E402

register_envs()

__all__ = [
    "SRLDesign",
    "SRLGymError",
    "InvalidDesignError",
    "ConfigError",
    "PhysicsDivergenceError",
    "__version__",
]
