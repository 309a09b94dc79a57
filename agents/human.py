"""Scripted human agents of `srl_gym.multiagent.human_srl_v0` (defined in `srl_gym.multiagent.humans`, part of the
HumanSRL-* envs; re-exported here beside the scripted SRL controllers)."""

from srl_gym.multiagent.humans import (
    HUMAN_POLICIES,
    DelayedHuman,
    LazyHuman,
    NoisyHuman,
    TrackingHuman,
    WeakHuman,
    make_human_policy,
)

__all__ = ["HUMAN_POLICIES", "DelayedHuman", "LazyHuman", "NoisyHuman", "TrackingHuman", "WeakHuman",
           "make_human_policy"]
