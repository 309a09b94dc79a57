"""Design problems: evaluate a population of designs, never propose one."""

from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES, HuoConfig, SRLDesignProblem

__all__ = ["OBJECTIVE_NAMES", "HuoConfig", "SRLDesignProblem"]
