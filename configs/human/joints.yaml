# Human joints: axis in the parent segment frame at the anatomical zero posture (standing, arms
# hanging, palms forward; x forward, y left, z up), written for the RIGHT side; the left side mirrors
# it in the sagittal plane (axis (x, y, z) -> (-x, y, -z)). Positive angle = the first named motion.
# range_deg: [negative-direction limit, positive-direction limit] in degrees, active ROM of healthy
#   adults (AAOS, "Joint Motion: Method of Measuring and Recording", 1965).
# mvc: maximal voluntary isometric torque [N m] in the [negative, positive] direction for a 75 kg
#   adult male, rounded representative values of the ranges reported by Harbo et al. 2012
#   (Eur. J. Appl. Physiol. 112:267-275) and Anderson et al. 2007 (J. Biomech. 40:3105-3113);
#   scaled linearly with body mass (see human.py). Not checked value-by-value against the sources.
reference_mass: 75.0
female_strength_ratio: 0.65   # women ~60-70 % of men (Harbo et al. 2012), applied to every joint
joints:
  lumbar_flex:   {segment: torso,     axis: [0, 1, 0],  range_deg: [-25, 80],  mvc: [230, 150]}  # extension / flexion
  lumbar_bend:   {segment: torso,     axis: [1, 0, 0],  range_deg: [-35, 35],  mvc: [120, 120]}  # left / right bend
  lumbar_rot:    {segment: torso,     axis: [0, 0, 1],  range_deg: [-45, 45],  mvc: [70, 70]}    # right / left rotation
  shoulder_flex: {segment: upper_arm, axis: [0, -1, 0], range_deg: [-60, 180], mvc: [85, 75]}    # extension / flexion
  shoulder_abd:  {segment: upper_arm, axis: [-1, 0, 0], range_deg: [-30, 180], mvc: [90, 70]}    # adduction / abduction
  shoulder_rot:  {segment: upper_arm, axis: [0, 0, 1],  range_deg: [-90, 70],  mvc: [40, 60]}    # external / internal
  elbow_flex:    {segment: forearm,   axis: [0, -1, 0], range_deg: [0, 150],   mvc: [55, 75]}    # extension / flexion
  wrist_flex:    {segment: hand,      axis: [0, -1, 0], range_deg: [-70, 80],  mvc: [10, 15]}    # extension / flexion
  hip_flex:      {segment: thigh,     axis: [0, -1, 0], range_deg: [-30, 120], mvc: [230, 160]}  # extension / flexion
  hip_abd:       {segment: thigh,     axis: [-1, 0, 0], range_deg: [-30, 45],  mvc: [140, 130]}  # adduction / abduction
  knee_flex:     {segment: shank,     axis: [0, 1, 0],  range_deg: [0, 135],   mvc: [240, 130]}  # extension / flexion
  ankle_flex:    {segment: foot,      axis: [0, -1, 0], range_deg: [-50, 20],  mvc: [170, 45]}   # plantar- / dorsiflexion
passive:                      # assumption: passive joint properties for a stable simulation
  damping: 1.0                # N m s/rad, joint viscous damping (soft-tissue and ligament losses)
  armature: 0.01              # kg m^2, added inertia regularising light distal segments
