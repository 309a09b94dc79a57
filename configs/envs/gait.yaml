# Reference treadmill gait of the scripted human in GaitFollow-v0 (srl_gym/human_motion.py: gait_reference).
# Source: Perry J, Burnfield JM. Gait Analysis: Normal and Pathological Function, 2nd ed. SLACK, 2010,
# chapters on hip, knee and ankle motion: sagittal joint angles at the boundaries of the eight gait phases
# (initial contact 0 %, loading response 12 %, mid stance 31 %, terminal stance 50 %, pre-swing 62 %,
# initial swing 75 %, mid swing 87 %, terminal swing 100 %) of free walking. The hip is the thigh relative
# to the vertical, as Perry reports it (our pelvis is held upright by the treadmill harness, so this is
# also the hip angle). These are the textbook's phase-boundary values, not digitised curves; a periodic
# Fourier series (``harmonics``) is fitted by least squares to a periodic monotone interpolation of them.
# Speed: the textbook's values are for free speed (~1.3 m/s); Huo's treadmill ran at 2.0 km/h. The
# stride time below is our choice for that speed (cadence ~83 steps/min, stride length 0.80 m); the hip
# excursion about its mean is scaled so that the stance foot moves backwards at the belt speed
# (see docs/paper_mapping.md, GaitFollow).
source: "Perry & Burnfield (2010), Gait Analysis, 2nd ed., phase-boundary sagittal angles of free walking"
phase_pct:   [0.0, 12.0, 31.0, 50.0, 62.0, 75.0, 87.0]   # 100 % = 0 % of the next cycle
hip_deg:     [20.0, 20.0, 0.0, -20.0, -5.0, 15.0, 25.0]   # + = flexion (thigh ahead of vertical)
knee_deg:    [5.0, 18.0, 5.0, 5.0, 40.0, 60.0, 25.0]      # + = flexion
ankle_deg:   [0.0, -10.0, 5.0, 10.0, -15.0, -5.0, 0.0]    # + = dorsiflexion
toe_off_pct: 62.0
harmonics: 6
speed_kmh: 2.0
stride_time_s: 1.45
