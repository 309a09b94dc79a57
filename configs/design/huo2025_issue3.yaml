name: issue3
description: "the reading shipped with issue #3: per-objective median scales, seat-off posture, vertical force, rated torque"
# Static design metrics of Huo et al. (2025), §II-B (eqs. 1-18). Values the paper leaves open are
# ours; docs/paper_mapping.md gives the reasons.
human: healthy_male
robot: srl_huo2025
workspace:
  n_samples: 10000          # Huo num(W)
  seed: 0                   # one seed for every workspace (common random numbers across designs)
  floor: true               # remove samples with a joint or the end effector below the floor
  mvee_tol: 1.0e-7          # every point inside (1 + tol); volume within (1 + tol)^(d/2) of the minimum
human_arm:
  side: right
  include_trunk: false      # W_h: arm joints only, trunk upright
cane:                       # W_c: a plumb single-point cane in the right hand
  elbow_fit_deg: 20.0       # fitting posture: handle at the grip with 20 deg of elbow flexion
  shoulder_flex_deg: [-30.0, 45.0]
  elbow_flex_deg: [0.0, 60.0]
sts:                        # triple-inverted-pendulum sit-to-stand (Huo §II-B-2, §IV-C-4 stages)
  stages: [0.0, 0.3, 0.45, 1.0]          # sitting, trunk lean (seat support), rise, stance
  shank_deg: [0.0, 0.0, 15.0, 0.0]
  knee_deg: [90.0, 90.0, 85.0, 0.0]
  trunk_lean_deg: [0.0, 40.0, 45.0, 0.0]
  seat_off: 0.3
  motion: config            # the keyframes above
  postures: seat_off        # one posture: the most demanding one after seat-off
  rule: vertical
  torque: rated             # rated | peak motor torque limits the support
  own_weight: false
  contact_origin: ankle
  force_cap_bw: 1.0         # F_H is capped at this many body weights (a singular leg bears any load)
  force_floor: 1.0          # N: F_H below this (contact unreachable) counts as this in f5
  kappa_bw: 1.0             # kappa of eq. (16) in body weights: f5 = 1 means full body-weight support
  kappa_n: null
srl:
  lower_ranges_deg: null
mass:
  leg_length: 0.9           # L0 of eq. (17), Huo §III
  inertia_end_effector: rubber_foot   # m5 of eq. (18): the lower-limb effector (Huo Fig. 2b)
phi:                        # eqs. (1)-(4): d_i = (f_i - ideal_i) / scale_i, Phi = (sum d_i^p)^(1/p) / divisor
  p: 2.0
  divisor: 11.0             # |A| of eq. (1), read as the number of distances in D(x)
  # PF of eq. (4): each objective's ideal value - identical ellipsoids (f1-f3 = 0), an unboundedly large
  # SRL ellipsoid (f4 -> 0), full body-weight support (f5 = 1), total length = L0 (f6 = 0), no inertia.
  ideal: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
  # scale_i = median |f_i - PF_i| over 256 uniform random designs (seed 0), from
  # `python -m design_loop.metrics --calibrate`; rerun it after changing the human, robot or workspaces.
  scale: [0.6079, 0.1083, 4.333, 0.1556, 0.4554, 0.0167, 1.879, 0.1084, 76.06, 0.1038, 1.205]
