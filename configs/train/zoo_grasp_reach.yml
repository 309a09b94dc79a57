# PPO for srl_gym/GraspReach-v0 in rl-baselines3-zoo's format: one entry per env id, the algorithm's arguments at
# the top level of the entry, `normalize` and `policy_kwargs` as Python strings. The same settings as the
# srl_gym/GraspReach-v0 entry of configs/train/ppo.yaml. It loads with srl-gym's command line
#   python -m srl_gym.train --algo ppo --env srl_gym/GraspReach-v0 -conf configs/train/zoo_grasp_reach.yml -f logs
# and with rl_zoo3's own
#   python -m rl_zoo3.train --algo ppo --env srl_gym/GraspReach-v0 --gym-packages srl_gym \
#       -conf configs/train/zoo_grasp_reach.yml
# srl_gym.train refuses the zoo keys it does not implement (env_wrapper other than srl_gym.wrappers.Residual,
# vec_env_wrapper, frame_stack, callback, monitor_kwargs, noise_type/noise_std, replay_buffer_class) by name.
srl_gym/GraspReach-v0:
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=[256, 256])"
