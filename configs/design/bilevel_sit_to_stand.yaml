# Bi-level design study on SitToStand-v0 (docs/bilevel.md): the learned score is the vastus-lateralis EMG-proxy
# reduction (%) against the unassisted human along the same motion.
# python -m design_loop.run --config configs/design/bilevel_sit_to_stand.yaml --out runs/bilevel_sit_to_stand
study: bilevel_sit_to_stand
tasks:
  - {task: sit_to_stand, score: emg_reduction_pct, weight: 1.0}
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
  pretrain_timesteps: 100000    # the shipped SitToStand PPO budget, over random designs
  finetune_timesteps: 10500
  scratch_timesteps: 100000
shortlist:
  top_k: 0
execution:
  executor: process
  workers: 2
  max_retries: 2
static: huo2025
reference_designs: [huo2025_optimal, huo2025_baseline]
