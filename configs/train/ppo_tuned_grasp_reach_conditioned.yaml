# PPO settings for the design-conditioned GraspReach agent (srl_gym/DesignConditioned-v0 over GraspReach-v0 with
# random designs in Huo's bounds), found by the Optuna search of `python -m srl_gym.train -optimize` (issue #15 item
# 4). A file of its own because ppo_tuned.yaml is keyed by env id and the design-conditioned SitToStand task shares
# this id. Search (2026-12-20, on the fixed IK controller):
# python -m srl_gym.train --env srl_gym/DesignConditioned-v0 --env-kwargs env_id=srl_gym/GraspReach-v0 \
#     randomize_design=true --config configs/train/ppo_residual.yaml -optimize -n 50000 --n-trials 8 \
#     --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 --objective return --enqueue-config \
#     --out runs/tune/grasp_conditioned_residual
# 8 trials (6 complete, 2 pruned), TPE, objective: mean return on 10 validation episodes (random designs; success
# moves in steps of 0.1 there). Trial 0 (ppo_residual's own settings, the former recipe): 461.3 at success 0.6; best,
# trial 2: 483.1 at 0.6; the others 324-452 (0.5-0.6). On the same episodes the IK controller scores 432.4 (0.6) and
# the former shipped agent, trained on the old controller, 389.4 (0.5).
srl_gym/DesignConditioned-v0:
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 2
  normalize: true
  residual: 0.1
  env_kwargs:
    env_id: srl_gym/GraspReach-v0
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
