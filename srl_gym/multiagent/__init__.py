"""PettingZoo envs with the human and the SRL as two agents (`human_srl_v0`) and single-agent views for SB3."""

from srl_gym.multiagent import human_srl_v0

__all__ = ["human_srl_v0"]
