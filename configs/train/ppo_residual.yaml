# PPO settings for residual learning over the scripted controllers (srl_gym/Residual-v0 through
# `python -m srl_gym.train --config configs/train/ppo_residual.yaml --residual SCALE`): the scripted controller
# already scores well, so the correction explores little (log_std_init -2: std 0.14 of the correction range, times the
# residual scale) and updates slowly (learning rate 1e-4, 5 epochs), so that PPO's early updates do not undo the
# controller. Numbers with an exponent need a dot (3.0e-4).
default:
  n_envs: 2
  n_timesteps: 200000
  policy: MlpPolicy
  normalize: true
  residual: 0.1
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
  hyperparameters:
    n_steps: 1024
    batch_size: 256
    n_epochs: 5
    learning_rate: 1.0e-4
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.1
    ent_coef: 0.0
