# Recipes of the pretrained agents shipped in srl_gym/pretrained/ (python -m srl_gym.pretrained build [--name N]).
# Each recipe is one `python -m srl_gym.train` run (hyperparameters from `config`, a file of configs/train/, default ppo.yaml,
# for the env id) followed by `python -m srl_gym.pretrained export`, which measures the agent beside the scripted
# controller on 20 seeded episodes (seeds 1,000,000 + e) and writes the manifest. Methods (issue #15):
#   pretrain: bc      - behaviour cloning of the scripted controller (demos episodes), then PPO fine-tuning;
#   residual: SCALE   - PPO learns a correction of the scripted controller's action (srl_gym/Residual-v0).
# GraspReach and the handover use residual learning: their scripted controller's joint set points follow timers and
# a global plan that are not functions of the observation, and its clone fails (docs/baselines.md).
sit_to_stand:  # ppo_tuned's SitToStand entry gave vastus -16.8 % but rectus femoris +1,152 % (this: +741 %, statics +774 %)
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
welibot_assist:  # BC + PPO (40 demos, 60k) reached success 0.8 / 4.1 mm vs the PD agent's 1.0 / 3.1 mm; residual x0.1
  env: srl_gym/WELiBotAssist-v0  # with ppo_residual's settings 3.110 vs 3.109 mm; ppo_tuned: the Optuna search's best
  config: ppo_tuned
  n_timesteps: 30000
  residual: 0.2
  env_kwargs: {motion: random}
gait_follow:  # BC (15 demos) + PPO 60k: overlap 0.853 vs the replay agent's 0.862, left soleus -16.4 % vs -20.4 %;
  env: srl_gym/GaitFollow-v0  # residual x0.1 with ppo_residual: 0.864, -19.8 %; ppo_tuned: the Optuna search's best
  config: ppo_tuned
  n_timesteps: 40000
  residual: 0.2
humansrl_sit_to_stand:  # BC (20 demos) + PPO 21k: vastus -17.3 % vs the scripted SRL's -17.9 %; residual with
  env: srl_gym/HumanSRL-SitToStand-v0  # ppo_residual: -18.6 %; ppo_tuned: the Optuna search's best
  config: ppo_tuned
  n_timesteps: 21000
  residual: 0.1
humansrl_gait:  # BC (15 demos) + PPO 60k: overlap 0.836 vs the scripted SRL's 0.862
  env: srl_gym/HumanSRL-Gait-v0
  config: ppo_residual
  n_timesteps: 40000
  residual: 0.1
grasp_reach:
  env: srl_gym/GraspReach-v0
  config: ppo_residual
  n_timesteps: 150000
  residual: 0.1
humansrl_handover:
  env: srl_gym/HumanSRL-Handover-v0
  config: ppo_residual
  n_timesteps: 50000
  residual: 0.1
grasp_reach_conditioned:
  env: srl_gym/DesignConditioned-v0
  env_kwargs: {env_id: srl_gym/GraspReach-v0, randomize_design: true}
  design_conditioned: true
  config: ppo_tuned_grasp_reach_conditioned  # the Optuna search's best (its header); before: ppo_residual
  n_timesteps: 150000
  residual: 0.1
sit_to_stand_conditioned:
  env: srl_gym/DesignConditioned-v0
  env_kwargs: {env_id: srl_gym/SitToStand-v0, randomize_design: true}
  design_conditioned: true  # BC (60 demos) + PPO 42k: vastus +12.6 % vs the statics controller's +4.6 % (20 designs)
  config: ppo_tuned_sit_to_stand_conditioned  # the Optuna search's best (its header); ppo_residual gave +4.3 %
  n_timesteps: 42000
  residual: 0.1
gait_follow_conditioned:  # the inner policy of the bi-level gait study (configs/design/bilevel_gait.yaml)
  env: srl_gym/DesignConditioned-v0
  env_kwargs: {env_id: srl_gym/GaitFollow-v0, randomize_design: true}
  design_conditioned: true
  config: ppo_residual
  n_timesteps: 40000
  residual: 0.1
