# Liu et al. (2024) Tables 2-7: SCA-HHO vs PSO, AOA, WOA on the exoskeleton workspace model (eq. 15).
study: liu2024_tables
problem: exo_liu2024
problem_args: {}
variants:          # weight ratios w1:w2
  "6:4": [0.6, 0.4]
  "5:5": [0.5, 0.5]
  "4:6": [0.4, 0.6]
algorithms: [scahho, pso, aoa, woa, hho, random]
pop: 100           # NP
iterations: 300    # T
seeds: 50          # "run independently 50 times"
enforce_length: false   # eq. (20) H2 + L2 + L3 <= 800 mm; the paper's optimum (200, 400, 400) violates it
threshold: null
conv_rel_tol: 0.001
params:
  pso: {v_max: 3.0, c1: 1.5, c2: 1.5, w_max: 0.8, w_min: 0.4}   # Liu §4
  aoa: {moa_min: 0.2, moa_max: 1.0, mu: 0.499, alpha: 5.0}      # Liu §4
  scahho: {a: 2.0, stagnation: 5}
workers: 2
budget: evaluations   # every algorithm gets NP x T = 30,000 evaluations; `--budget iterations` = the paper's convention
table: liu
