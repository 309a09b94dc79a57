# PPO hyperparameters per env id (rl-baselines3-zoo style). `default` applies to ids without an entry.
# Numbers with an exponent need a dot (3.0e-4, not 3e-4: YAML 1.1 reads 3e-4 as a string).
default:
  n_envs: 2
  n_timesteps: 200000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [256, 256]}
  hyperparameters:
    n_steps: 1024
    batch_size: 256
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
srl_gym/GraspReach-v0:
  n_envs: 2
  n_timesteps: 500000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [256, 256], log_std_init: -0.5}
  hyperparameters:
    n_steps: 1024
    batch_size: 256
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
srl_gym/Bracing-v0:
  n_envs: 2
  n_timesteps: 50000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [64, 64]}
  hyperparameters:
    n_steps: 512
    batch_size: 128
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.95
    gae_lambda: 0.95
    ent_coef: 0.0
srl_gym/GaitFollow-v0:
  n_envs: 2
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
  hyperparameters:
    n_steps: 1000               # one 10 s episode per env
    batch_size: 200
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0

srl_gym/SitToStand-v0:
  n_envs: 2
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
  hyperparameters:
    n_steps: 1050               # 3 episodes of 350 steps per env
    batch_size: 210
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
srl_gym/WELiBotAssist-v0:
  n_envs: 2
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: true
  env_kwargs: {motion: random}
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
  hyperparameters:
    n_steps: 1000               # 4 episodes of 250 steps per env
    batch_size: 250
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0

# Residual PPO over the scripted controllers (python -m srl_gym.train --config configs/train/ppo_residual.yaml ...)
# lives in its own file; see docs/baselines.md for the measured comparison of methods.
