# Default reading of Huo et al. (2025) §II-B (eqs. 1-18): every value the paper leaves open is a named field;
# docs/paper_mapping.md ("Readings") says why each is defensible on its own. Other readings in this folder
# (huo2025_*.yaml) name this file with `base: huo2025` and override fields; `python -m design_loop.readings`
# scores them all against everything the paper reports.
name: default
description: "literal eq. (4) D = F - PF with PF the ideal point and no scaling, kappa = 1 body weight; F_H = the
  Fig. 21 support profile the SRL can hold along SitToStand-v0's motion (most vertical push in a 60 deg cone, peak
  torque, own weight)"
human: healthy_male
robot: srl_huo2025
workspace:
  n_samples: 10000          # Huo num(W)
  seed: 0                   # one seed for every workspace (common random numbers across designs)
  floor: true               # remove samples with a joint or the end effector below the floor
  mvee_tol: 1.0e-7          # every point inside (1 + tol); volume within (1 + tol)^(d/2) of the minimum
srl:
  lower_ranges_deg: null    # lower mode uses the structure's joint ranges (the same joints as the upper mode)
human_arm:
  side: right
  include_trunk: false      # W_h: arm joints only, trunk upright
  ranges_deg: null          # the human model's anatomical (AAOS) ranges
cane:                       # W_c: a plumb single-point cane in the right hand
  elbow_fit_deg: 20.0       # fitting posture: handle at the grip with 20 deg of elbow flexion
  shoulder_flex_deg: [-30.0, 45.0]
  elbow_flex_deg: [0.0, 60.0]
sts:                        # F_H of eq. (16) (srl_gym.statics.sts.STSForceModel)
  motion: sit_to_stand      # the keyframes of SitToStand-v0 (configs/envs/sit_to_stand.yaml), as the controller
  postures: motion          # 9 postures from seat-off to standing, the foot fixed where it was placed
  n_postures: 9
  aggregate: profile        # F_H = the largest peak P of the Fig. 21 profile P w(s) held at every posture
  rule: max_vertical        # the most vertical support a push within 60 deg of vertical gives; shared with STSSupportAgent
  torque: peak              # Table II peak torque: STS support lasts ~2 s
  own_weight: true          # the SRL's gravity torques in the budget, F_H net of its weight
  contact_origin: ankle     # c = forward offset of the foot from the human's feet (the sole point under the ankle)
  force_cap_bw: 1.0         # F_H is capped at this many body weights (a singular, straight leg bears any load)
  force_floor: 1.0          # N: F_H below this (no support) counts as this in f5
  kappa_bw: 1.0             # kappa of eq. (16): f5 = 1 means full body-weight support
  kappa_n: null
mass:
  leg_length: 0.9           # L0 of eq. (17), Huo §III
  inertia_end_effector: rubber_foot   # m5 of eq. (18): the lower-limb effector (Huo Fig. 2b)
  inertia_radius: sum       # eq. (18): r_i = l_1 + ... + l_i (the distance the text describes)
  rho: null                 # eq. (17): the tube's linear density 0.208 kg/m (Table II), so f6 is a mass [kg]
phi:                        # eqs. (1)-(4): d_i = (f_i - ideal_i) / scale_i, Phi = (sum d_i^p)^(1/p) / divisor
  p: 2.0
  divisor: 11.0             # |A| of eq. (1), read as the number of distances in D(x)
  # PF of eq. (4) = the ideal point: identical ellipsoids (f1-f3 = 0), an unboundedly large SRL ellipsoid
  # (f4 -> 0), unbounded support (f5 -> 0), total length = L0 (f6 = 0), no inertia (f7 = 0)
  ideal: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  scale: null               # D = F - PF as printed (no per-objective normalisation)
  smad: cosine_distance     # eq. (13) read as the cosine distance 1 - |cos angle|
