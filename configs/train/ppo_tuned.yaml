# PPO settings found by the Optuna search of `python -m srl_gym.train -optimize` (srl_gym.tune; issue #15 item 4),
# one entry per env id in srl-gym's layout. Each entry names its search: the command, the trials and what the best
# one scored on the validation episodes (seeds 20,000 + e). The full trial tables are in docs/baselines.md.
# The design-conditioned tasks share the id srl_gym/DesignConditioned-v0, so their searched entries are files of
# their own: ppo_tuned_sit_to_stand_conditioned.yaml (and ppo_tuned_grasp_reach_conditioned.yaml where it exists).

# python -m srl_gym.train --env srl_gym/WELiBotAssist-v0 --config configs/train/ppo_residual.yaml \
#     --env-kwargs motion=random -optimize -n 30000 --n-trials 10 --n-startup-trials 4 --n-evaluations 3 \
#     --eval-episodes 10 --out runs/tune/welibot_residual
# 10 trials (6 complete, 4 pruned), TPE, objective: tracking RMS on 10 validation episodes. Best (trial 4):
# 3.064 mm; the PD agent scores 3.235 mm on the same episodes, the other complete trials 3.09-3.25 mm.
srl_gym/WELiBotAssist-v0:
  n_envs: 2
  n_timesteps: 30000
  policy: MlpPolicy
  normalize: true
  residual: 0.2
  env_kwargs: {motion: random}
  policy_kwargs: {net_arch: [64, 64], log_std_init: -1.445}
  hyperparameters:
    n_steps: 1024
    batch_size: 256
    n_epochs: 5
    learning_rate: 6.831e-4
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.3
    ent_coef: 2.1e-7

# python -m srl_gym.train --env srl_gym/GaitFollow-v0 --config configs/train/ppo_residual.yaml -optimize -n 40000 \
#     --n-trials 8 --n-startup-trials 3 --n-evaluations 4 --eval-episodes 10 \
#     --objective emg_change_vs_no_device_pct.soleus_l --direction minimize --out runs/tune/gait_residual
# 8 trials (4 complete, 4 pruned), TPE, objective: the left soleus change vs no device on 10 validation episodes
# (the calf reduction is the target the residual agent of ppo_residual missed). Best (trial 2): -20.44 % at stance
# overlap 0.864; the replay agent scores -20.04 % at 0.861 on the same episodes, the other complete trials
# -15.8 to -20.0 %.
srl_gym/GaitFollow-v0:
  n_envs: 2
  n_timesteps: 40000
  policy: MlpPolicy
  normalize: true
  residual: 0.2
  policy_kwargs: {net_arch: [64, 64], log_std_init: -1.692}
  hyperparameters:
    n_steps: 1024
    batch_size: 256
    n_epochs: 5
    learning_rate: 8.973e-4
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.3
    ent_coef: 2.4e-8

# python -m srl_gym.train --env srl_gym/SitToStand-v0 --config configs/train/ppo_finetune.yaml --pretrain bc --demos 30 \
#     -optimize -n 21000 --n-trials 8 --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 --out runs/tune/sts_bc
# 8 trials (6 complete, 2 pruned), TPE, objective: the vastus lateralis reduction vs no device on 10 validation
# episodes. Best (trial 3): 15.99 %; the statics controller scores 12.94 % on the same episodes, the other complete
# trials 12.9-15.5 %. The shipped sit_to_stand agent does NOT use this entry: retrained with it (seed 0), it lowers
# the vastus lateralis by 16.8 % vs no device (the statics controller: 12.9 %) but raises the rectus femoris by
# +1,152 % (the statics controller: +774 %, the shipped agent: +741 %), because the reward counts the vastus only.
srl_gym/SitToStand-v0:
  n_envs: 2
  n_timesteps: 21000
  policy: MlpPolicy
  normalize: true
  pretrain: bc
  demos: 30
  policy_kwargs: {net_arch: [64, 64], log_std_init: -0.823}
  hyperparameters:
    n_steps: 512
    batch_size: 256
    n_epochs: 5
    learning_rate: 4.18e-5
    gamma: 0.99
    gae_lambda: 0.98
    clip_range: 0.2
    ent_coef: 7.56e-5

# python -m srl_gym.train --env srl_gym/HumanSRL-SitToStand-v0 --config configs/train/ppo_residual.yaml -optimize \
#     -n 21000 --n-trials 8 --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 \
#     --out runs/tune/humansrl_sts_residual
# 8 trials (7 complete, 1 pruned), TPE, objective: the vastus lateralis reduction vs the unassisted reference on 10
# validation episodes. Best (trial 5): 19.21 %; the scripted SRL scores 18.41 % on the same episodes, the other
# complete trials 17.2-18.5 %.
srl_gym/HumanSRL-SitToStand-v0:
  n_envs: 2
  n_timesteps: 21000
  policy: MlpPolicy
  normalize: true
  residual: 0.1
  policy_kwargs: {net_arch: [256, 256], log_std_init: -0.635}
  hyperparameters:
    n_steps: 256
    batch_size: 128
    n_epochs: 5
    learning_rate: 5.985e-4
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.1
    ent_coef: 1.23e-6

# python -m srl_gym.train --env srl_gym/Bracing-v0 --config configs/train/ppo_finetune.yaml --pretrain bc --demos 40 \
#     -optimize -n 10240 --n-trials 10 --n-startup-trials 4 --n-evaluations 3 --eval-episodes 10 --out runs/tune/bracing_bc
# 10 trials (10 complete), TPE, objective: mean tau_H^2 on 10 validation episodes (lower is better). Best (trial 3):
# 1,457 N^2 m^2 (lr 2.2e-4, n_steps 1024, batch 128, clip 0.3, entropy 5.9e-3, 256x256, log-std -1.57); the other
# trials 1,523-2,033. Every trial scored worse than ppo_finetune's hand-set settings, whose shipped agent scores
# 1,328 on the same episodes (the analytic controller 1,306), so this entry keeps those settings (the shipped
# bracing agent's recipe).
srl_gym/Bracing-v0:
  n_envs: 2
  n_timesteps: 10240
  policy: MlpPolicy
  normalize: true
  pretrain: bc
  demos: 40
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

# python -m srl_gym.train --env srl_gym/HumanSRL-Gait-v0 --config configs/train/ppo_residual.yaml -optimize -n 40000 \
#     --n-trials 8 --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 --out runs/tune/humansrl_gait_residual
# 8 trials (3 complete, 5 pruned after 13-27k steps), TPE, objective: stance overlap on 10 validation episodes. Best
# (trial 0): 0.8623; the other complete trials 0.8556-0.8568. The scripted SRL scores 0.8608 and the shipped
# humansrl_gait agent (ppo_residual, x0.1) 0.8622 on the same episodes: a tie, so its recipe keeps ppo_residual.
srl_gym/HumanSRL-Gait-v0:
  n_envs: 2
  n_timesteps: 40000
  policy: MlpPolicy
  normalize: true
  residual: 0.05
  policy_kwargs: {net_arch: [64, 64], log_std_init: -2.642}
  hyperparameters:
    n_steps: 512
    batch_size: 128
    n_epochs: 5
    learning_rate: 3.832e-4
    gamma: 0.99
    gae_lambda: 0.98
    clip_range: 0.2
    ent_coef: 5.9e-6

# python -m srl_gym.train --env srl_gym/GraspReach-v0 --config configs/train/ppo_residual.yaml -optimize -n 50000 \
#     --n-trials 8 --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 --objective return --enqueue-config \
#     --out runs/tune/grasp_residual
# 8 trials (7 complete, 1 pruned), TPE, objective: mean return on 10 validation episodes (the success rate saturates:
# 1.0 in 5 of the 7 complete trials). Best: trial 0, ppo_residual's own settings (--enqueue-config; entropy 1e-8 for
# its 0, the searched range's floor), 825.1 at success 1.0; the sampled trials 669-795. The IK controller scores
# 718.6 (success 0.9) and the shipped grasp_reach agent 798.9 (1.0) on the same episodes. So the entry keeps
# ppo_residual's settings (2026-12-20, on the fixed IK controller).
srl_gym/GraspReach-v0:
  n_envs: 2
  n_timesteps: 50000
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

# python -m srl_gym.train --env srl_gym/HumanSRL-Handover-v0 --config configs/train/ppo_residual.yaml -optimize \
#     -n 50000 --n-trials 8 --n-startup-trials 3 --n-evaluations 3 --eval-episodes 10 --enqueue-config \
#     --out runs/tune/humansrl_handover_residual
# 8 trials (5 complete, 3 pruned after 33k steps), TPE, objective: success rate on 10 validation episodes. Trial 0
# (ppo_residual's own settings), trials 1 and 7 tie at 0.9 (returns 1549, 1499, 1552); trials 2 and 4 reach 0.8. The
# scripted SRL scores 0.9 (1545) and the shipped humansrl_handover agent 0.9 (1509) on the same episodes: a tie, so
# the entry keeps ppo_residual's settings (2026-12-20, on the fixed IK controller, before the held-object adhesion
# entered the stance legs' load, which moves the EMG terms of this view's reward).
srl_gym/HumanSRL-Handover-v0:
  n_envs: 2
  n_timesteps: 50000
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
