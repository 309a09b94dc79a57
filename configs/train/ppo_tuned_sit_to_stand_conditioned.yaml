# PPO settings for the design-conditioned SitToStand agent (srl_gym/DesignConditioned-v0 over SitToStand-v0 with
# random designs in Huo's bounds), found by the Optuna search of `python -m srl_gym.train -optimize` (issue #15 item
# 4). A file of its own because ppo_tuned.yaml is keyed by env id and the design-conditioned GraspReach task shares
# this id. Search (2026-12-20):
# python -m srl_gym.train --env srl_gym/DesignConditioned-v0 --env-kwargs env_id=srl_gym/SitToStand-v0 \
#     randomize_design=true --config configs/train/ppo_residual.yaml -optimize -n 42000 --n-trials 8 \
#     --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 --objective emg_change_pct.vastus_lateralis_r \
#     --direction minimize --enqueue-config --out runs/tune/sts_conditioned_residual
# 8 trials (3 complete, 5 pruned after 14k steps), TPE, objective: the vastus lateralis change vs the unassisted
# reference on 10 validation episodes (random designs mostly load the human, so the changes are positive). Trial 0
# (ppo_residual's own settings, the shipped agent's former recipe): +23.7 %; trial 1: +21.7 %; best, trial 2: +20.3 %.
# On the same episodes the statics controller gives +22.4 % and the former shipped agent +23.3 %.
srl_gym/DesignConditioned-v0:
  n_timesteps: 42000
  policy: MlpPolicy
  n_envs: 2
  normalize: true
  residual: 0.1
  env_kwargs:
    env_id: srl_gym/SitToStand-v0
    randomize_design: true
  n_steps: 512
  batch_size: 128
  n_epochs: 5
  learning_rate: 5.236e-5
  gamma: 0.98
  gae_lambda: 0.9
  clip_range: 0.2
  ent_coef: 8.516e-3
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-1.367)
