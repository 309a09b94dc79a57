# Reference sit-to-stand of the scripted human in SitToStand-v0 (srl_gym/human_motion.py): Huo's four
# stages (§IV-C-4: upright sitting, trunk lean with seat support, rise, full stance) as keyframes of the
# sagittal triple pendulum. Angles [deg]: shank from vertical (+ = knee ahead of the ankle), knee flexion,
# trunk (HAT) lean from vertical. Chosen so the motion is dynamically feasible: the feet are placed a little
# behind the knees (shank +15 deg seated) and the trunk leans 50 deg, which brings the centre of mass near
# the heels at seat-off (the static-metric keyframes of configs/design/huo2025.yaml keep the shank vertical,
# leaving the CoM 14 cm behind the heels, a posture a human cannot rise from without help).
# The seated knee angle is recomputed from the chair height (thighs on the seat).
stages: [0.0, 0.35, 0.5, 1.0]
shank_deg: [15.0, 18.0, 22.0, 0.0]
knee_deg: [105.0, 108.0, 95.0, 0.0]
trunk_lean_deg: [0.0, 50.0, 45.0, 0.0]
seat_off: 0.35
