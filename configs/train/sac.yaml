# SAC hyperparameters per env id (rl-baselines3-zoo style).
default:
  n_envs: 1
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [256, 256]}
  hyperparameters:
    learning_rate: 3.0e-4
    buffer_size: 300000
    batch_size: 256
    learning_starts: 1000
    gamma: 0.98
    tau: 0.02
    train_freq: 1
    gradient_steps: 1
