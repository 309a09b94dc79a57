# Recipes of the pretrained agents shipped in srl_gym/pretrained/ (python -m srl_gym.pretrained build [--name N]).
# Each recipe is one `python -m srl_gym.train` run (hyperparameters from `config`, a file of configs/train/, default ppo.yaml,
# for the env id) followed by `python -m srl_gym.pretrained export`, which measures the agent beside the scripted
# controller on 20 seeded episodes (seeds 1,000,000 + e) and writes the manifest. Methods (issue #15):
#   pretrain: bc      - behaviour cloning of the scripted controller (demos episodes), then PPO fine-tuning;
#   residual: SCALE   - PPO learns a correction of the scripted controller's action (srl_gym/Residual-v0).
# GraspReach and the handover use residual learning: their scripted controller's joint set points follow timers and
# a global plan that are not functions of the observation, and its clone fails (docs/baselines.md).
sit_to_stand:
  env: srl_gym/SitToStand-v0
  config: ppo_finetune
  n_timesteps: 21000
  pretrain: bc
  demos: 30
bracing:
  env: srl_gym/Bracing-v0
  config: ppo_finetune
  n_timesteps: 10240
  pretrain: bc
  demos: 40
welibot_assist:
  env: srl_gym/WELiBotAssist-v0
  config: ppo_finetune
  n_timesteps: 60000
  pretrain: bc
  demos: 40
  env_kwargs: {motion: random}
gait_follow:
  env: srl_gym/GaitFollow-v0
  config: ppo_finetune
  n_timesteps: 60000
  pretrain: bc
  demos: 15
humansrl_sit_to_stand:
  env: srl_gym/HumanSRL-SitToStand-v0
  config: ppo_finetune
  n_timesteps: 21000
  pretrain: bc
  demos: 20
humansrl_gait:
  env: srl_gym/HumanSRL-Gait-v0
  config: ppo_finetune
  n_timesteps: 60000
  pretrain: bc
  demos: 15
grasp_reach:
  env: srl_gym/GraspReach-v0
  config: ppo_residual
  n_timesteps: 150000
  residual: 0.1
humansrl_handover:
  env: srl_gym/HumanSRL-Handover-v0
  config: ppo_residual
  n_timesteps: 100000
  residual: 0.1
grasp_reach_conditioned:
  env: srl_gym/DesignConditioned-v0
  env_kwargs: {env_id: srl_gym/GraspReach-v0, randomize_design: true}
  design_conditioned: true
  config: ppo_residual
  n_timesteps: 150000
  residual: 0.1
sit_to_stand_conditioned:
  env: srl_gym/DesignConditioned-v0
  env_kwargs: {env_id: srl_gym/SitToStand-v0, randomize_design: true}
  design_conditioned: true
  config: ppo_finetune
  n_timesteps: 42000
  pretrain: bc
  demos: 60
