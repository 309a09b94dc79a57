# Huo et al. (2025) Table I: optimisers on the SRL design problem (Phi of configs/design/huo2025.yaml).
# The paper's BOEA, SMEA-PF, VMEF, MSPSO and MEFA-CD have no established open implementation and are
# not run; NSGA-II (pymoo), PSO (pymoo), the plain firefly algorithm (niapy), HHO/SCA-HHO, WOA, AOA and
# random search are.
study: huo2025_table1
problem: srl_huo2025
problem_args: {config: huo2025}
algorithms: [mscfa, nsga2, pso, firefly, scahho, woa, aoa, random]
pop: 81            # Huo §II-C-2
iterations: 300    # MaxDT
seeds: 10          # "each algorithm was executed 10 times"
threshold: null    # the paper's 0.2 is on its own Phi scale; ours: first iteration within 1 % of the final
conv_rel_tol: 0.01
params:
  pso: {v_max: 0.1}   # |v| <= 0.1 m per iteration: a fifth of the link range, as pymoo's default rate
workers: 2
budget: evaluations   # every algorithm gets pop x iterations = 24,300 evaluations; `--budget iterations` = the paper's
# per-iteration convention. Reduced budget (~13 min on 2 cores): --algorithms mscfa nsga2 pso random --seeds 5 --iterations 100
table: huo
