# TD3 hyperparameters per env id (rl-baselines3-zoo style).
default:
  n_envs: 1
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [256, 256]}
  hyperparameters:
    learning_rate: 1.0e-3
    buffer_size: 300000
    batch_size: 256
    learning_starts: 1000
    gamma: 0.98
    train_freq: 1
    gradient_steps: 1
