# Bi-level design study on GraspReach-v0 (docs/bilevel.md): MSCFA over (l1..l4, c) outside, the success rate of a
# design-conditioned PPO policy inside, compared with the static Phi of Huo et al. (configs/design/huo2025.yaml).
# python -m design_loop.run --config configs/design/bilevel_grasp_reach.yaml --out runs/bilevel_grasp_reach
study: bilevel_grasp_reach
tasks:
  - {task: grasp_reach, score: success_rate, weight: 1.0}
objective: learned          # learned | static | both (objective vectors (Phi, -score); needs mscfa or nsga2)
optimizer:
  name: mscfa               # any of design_loop.optimizers.OPTIMIZERS
  pop: 8
  iterations: 10
  seed: 0
inner:
  mode: conditioned         # conditioned | finetune | scratch | scripted
  algo: ppo
  train_seed: 0
  eval_seed: 1000000        # episode e of every design: seed eval_seed + e
  episodes: 3
  pretrain_timesteps: 500000    # the shipped GraspReach PPO budget (configs/train/ppo.yaml), over random designs
  finetune_timesteps: 10000
  scratch_timesteps: 100000
shortlist:
  top_k: 0                  # > 0: also train the top-k designs from scratch (mode scratch)
execution:
  executor: process         # process | ray | serial
  workers: 2
  max_retries: 2
static: huo2025
reference_designs: [huo2025_optimal, huo2025_baseline]
