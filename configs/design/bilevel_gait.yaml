# Bi-level design study on GaitFollow-v0 (docs/bilevel.md): the learned score is the calf (soleus, medial
# gastrocnemius) EMG-proxy reduction (%) against the unassisted human at the same states; 10 s episodes.
# python -m design_loop.run --config configs/design/bilevel_gait.yaml --out runs/bilevel_gait
study: bilevel_gait
tasks:
  - {task: gait, score: calf_emg_reduction_pct, weight: 1.0}
objective: learned
optimizer:
  name: mscfa
  pop: 8
  iterations: 10
  seed: 0
inner:
  mode: conditioned
  algo: ppo
  train_seed: 0
  eval_seed: 1000000
  episodes: 3
  pretrain_timesteps: 100000    # the shipped GaitFollow PPO budget, over random designs
  finetune_timesteps: 10000
  scratch_timesteps: 100000
shortlist:
  top_k: 0
execution:
  executor: process
  workers: 2
  max_retries: 2
static: huo2025
reference_designs: [huo2025_optimal, huo2025_baseline]
