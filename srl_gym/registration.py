"""Gymnasium registration of every srl-gym env id (string entry points; episode limits live here).

Registration runs when ``srl_gym`` is imported; ``gym.make("srl_gym:srl_gym/GraspReach-v0")`` imports
the package for the caller (Gymnasium 1.x has no entry-point plugins).
"""

from __future__ import annotations

import gymnasium as gym

#: id -> (entry point, max_episode_steps)
ENVS = {
    "srl_gym/GraspReach-v0": ("srl_gym.envs.grasp_reach:GraspReachEnv", 300),
    "srl_gym/Bracing-v0": ("srl_gym.envs.bracing:BracingEnv", 100),
    "srl_gym/SitToStand-v0": ("srl_gym.envs.sit_to_stand:SitToStandEnv", 350),
    "srl_gym/GaitFollow-v0": ("srl_gym.envs.gait_follow:GaitFollowEnv", 1000),
    "srl_gym/WELiBotAssist-v0": ("srl_gym.envs.welibot:WELiBotAssistEnv", 250),
    # single-agent views of srl_gym.multiagent.human_srl_v0: the SRL with a scripted human agent
    "srl_gym/HumanSRL-SitToStand-v0": ("srl_gym.multiagent.single_agent:HumanSRLSitToStandEnv", 350),
    "srl_gym/HumanSRL-Gait-v0": ("srl_gym.multiagent.single_agent:HumanSRLGaitEnv", 1000),
    "srl_gym/HumanSRL-Handover-v0": ("srl_gym.multiagent.single_agent:HumanSRLHandoverEnv", 500),
}

#: id -> the scripted controller (``"module:Class"`` in the ``agents`` package, resolved on demand by
#: `srl_gym.policy.scripted_controller`; srl_gym does not import agents). The HumanSRL-* views use their task's.
SCRIPTED = {
    "srl_gym/GraspReach-v0": "agents.scripted:IKGraspAgent",
    "srl_gym/Bracing-v0": "agents.scripted:AnalyticBracingAgent",
    "srl_gym/SitToStand-v0": "agents.scripted:STSSupportAgent",
    "srl_gym/GaitFollow-v0": "agents.scripted:GaitReplayAgent",
    "srl_gym/WELiBotAssist-v0": "agents.scripted:WELiBotPDAgent",
}

#: Wrappers over the task ids above (not tasks themselves, so not in ENVS and its contract tests).
WRAPPER_ENVS = {
    "srl_gym/DesignConditioned-v0": "srl_gym.wrappers:make_design_conditioned",  # limits from the wrapped id
    "srl_gym/Residual-v0": "srl_gym.wrappers:make_residual",  # residual learning over the scripted controller
}


def register_envs() -> None:
    for env_id, (entry, steps) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, max_episode_steps=steps)
    for env_id, entry in WRAPPER_ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)
