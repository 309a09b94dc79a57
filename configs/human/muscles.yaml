# EMG proxy muscle groups (srl_gym/emg.py). A PROXY, not a musculoskeletal model: each group's
# torque capacity about a joint is a share of that joint's MVC torque in the direction it acts, so
# that all agonists at activation 1 produce exactly the MVC torque of joints.yaml.
# sign: +1 acts in the joint's positive direction (joints.yaml), -1 in the negative one.
# Shares are rounded relative contributions, proportional to the groups' maximal isometric forces
# times typical moment arms in the OpenSim models of Rajagopal et al. 2016 (lower limb and trunk,
# IEEE TBME 63:2068) and Holzbaur et al. 2005 (upper limb, Ann. Biomed. Eng. 33:829); they are
# assumptions at the level of "which muscles share a joint torque", not measured data.
# Biarticular groups (gastrocnemius, rectus femoris, hamstrings, biceps, triceps) couple joints.
# Per-side groups exist for "right" and "left"; names get the suffix _r / _l.
per_side:
  soleus:               {ankle_flex: [-1, 0.6]}                     # plantarflexion
  medial_gastrocnemius: {ankle_flex: [-1, 0.4], knee_flex: [1, 0.3]}   # the gastrocnemii
  tibialis_anterior:    {ankle_flex: [1, 1.0]}                      # dorsiflexion
  vastus_lateralis:     {knee_flex: [-1, 0.8]}                      # the vasti, knee extension
  rectus_femoris:       {knee_flex: [-1, 0.2], hip_flex: [1, 0.3]}
  hamstrings:           {knee_flex: [1, 0.7], hip_flex: [-1, 0.4]}
  gluteus_maximus:      {hip_flex: [-1, 0.6]}
  iliopsoas:            {hip_flex: [1, 0.7]}
  gluteus_medius:       {hip_abd: [1, 1.0]}
  adductors:            {hip_abd: [-1, 1.0]}
  anterior_deltoid:     {shoulder_flex: [1, 0.75], shoulder_abd: [1, 0.3]}
  middle_deltoid:       {shoulder_abd: [1, 0.7]}
  posterior_deltoid:    {shoulder_flex: [-1, 0.4]}
  latissimus_dorsi:     {shoulder_flex: [-1, 0.45], shoulder_abd: [-1, 0.5]}
  pectoralis_major:     {shoulder_abd: [-1, 0.5], shoulder_rot: [1, 0.4]}
  infraspinatus:        {shoulder_rot: [-1, 1.0]}                   # external rotation
  subscapularis:        {shoulder_rot: [1, 0.6]}                    # internal rotation
  biceps_brachii:       {elbow_flex: [1, 0.5], shoulder_flex: [1, 0.25]}
  brachialis:           {elbow_flex: [1, 0.5]}
  triceps:              {elbow_flex: [-1, 1.0], shoulder_flex: [-1, 0.15]}
  wrist_flexors:        {wrist_flex: [1, 1.0]}
  wrist_extensors:      {wrist_flex: [-1, 1.0]}
  erector_spinae:       {lumbar_flex: [-1, 0.5], lumbar_bend: [1, 0.5]}   # right: bends right (+)
  obliques:             {lumbar_flex: [1, 0.2], lumbar_bend: [1, 0.5], lumbar_rot: [1, 1.0]}
midline:
  rectus_abdominis:     {lumbar_flex: [1, 0.6]}
