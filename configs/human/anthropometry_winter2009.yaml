# Body-segment parameters as fractions of body height H and body mass M.
# Source: D. A. Winter, "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley, 2009:
#   Fig. 4.1 (segment lengths as fractions of H) and Table 4.1 (segment mass / M, centre of mass
#   from the proximal end / segment length, radius of gyration about the CoM / segment length).
# Longitudinal radii of gyration (not in Winter's table) are de Leva's (J. Biomech. 29(9):1223-1230,
# 1996, Table 4, males). Entries marked "assumption" are ours; docs/paper_mapping.md gives the reasons.
source: "Winter (2009) Table 4.1 and Fig. 4.1; longitudinal radii from de Leva (1996) Table 4"
levels:                 # heights above the floor, fraction of H (Winter Fig. 4.1)
  shoulder: 0.818       # glenohumeral joint centre
  hip: 0.530            # hip joint centre (greater trochanter level)
  knee: 0.285
  ankle: 0.039
  lumbar: 0.600         # assumption: L4/L5 joint at the iliac-crest level
  head_top: 1.000
widths:                 # fraction of H
  shoulder: 0.259       # distance between the two glenohumeral joint centres (Winter Fig. 4.1)
  hip: 0.191            # bitrochanteric width (Winter Fig. 4.1)
  hip_joint_fraction: 0.5   # assumption: hip joint centres 0.5 x hip width apart
  foot: 0.055
  trunk_depth: 0.110    # assumption: antero-posterior depth of pelvis and torso boxes
lengths:                # fraction of H (Winter Fig. 4.1)
  upper_arm: 0.186
  forearm: 0.146
  hand: 0.108
  thigh: 0.245
  shank: 0.246
  foot: 0.152
foot_heel_fraction: 0.25   # assumption: the ankle lies 0.25 foot-lengths in front of the heel
segments:               # mass/M, CoM from proximal end / length, r_gyr (transverse, longitudinal) / length
  upper_arm: {mass: 0.028, com: 0.436, rgyr_transverse: 0.322, rgyr_longitudinal: 0.158}
  forearm:   {mass: 0.016, com: 0.430, rgyr_transverse: 0.303, rgyr_longitudinal: 0.121}
  hand:      {mass: 0.006, com: 0.506, rgyr_transverse: 0.297, rgyr_longitudinal: 0.401}
  thigh:     {mass: 0.100, com: 0.433, rgyr_transverse: 0.323, rgyr_longitudinal: 0.149}
  shank:     {mass: 0.0465, com: 0.433, rgyr_transverse: 0.302, rgyr_longitudinal: 0.103}
  foot:      {mass: 0.0145, com: 0.500, rgyr_transverse: 0.475, rgyr_longitudinal: 0.124}
# Trunk: Winter's pelvis (L4/L5 to greater trochanter, CoM 0.105 from L4/L5) and the rest of the
# trunk with head and neck (abdomen 0.139 + thorax 0.216 + head-neck 0.081 = 0.436 M). The torso CoM
# is placed so that pelvis + torso has Winter's trunk-head-neck CoM: 0.66 of the way from the greater
# trochanter to the glenohumeral joint. Winter gives no radii of gyration for these two segments:
# they are uniform boxes (assumption).
pelvis: {mass: 0.142, com: 0.105}
torso: {mass: 0.436}
trunk_head_neck_com: 0.66
