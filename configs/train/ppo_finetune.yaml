# PPO settings for fine-tuning a behaviour-cloned policy (python -m srl_gym.train --config
# configs/train/ppo_finetune.yaml --pretrain bc --demos N): the cloned policy already scores close to the scripted
# controller, so RL explores little around it (log_std_init -2: the std the clone starts from) and updates slowly
# (learning rate 1e-4, clip 0.1, 5 epochs) so that the first updates with a fresh critic do not undo the clone.
default:
  n_envs: 2
  n_timesteps: 50000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [256, 256], log_std_init: -2.0}
  hyperparameters:
    n_steps: 1024
    batch_size: 256
    n_epochs: 5
    learning_rate: 1.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.1
    ent_coef: 0.0
srl_gym/GaitFollow-v0:
  n_envs: 2
  n_timesteps: 60000
  policy: MlpPolicy
  normalize: true
  policy_kwargs: {net_arch: [256, 256], log_std_init: -2.0}
  hyperparameters:
    n_steps: 1000
    batch_size: 250
    n_epochs: 5
    learning_rate: 1.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.1
    ent_coef: 0.0
