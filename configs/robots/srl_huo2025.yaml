# Kinematic structure of the waist-mounted 4-DoF general-purpose SRL of Huo et al. (2025), §II-A,
# Fig. 2 and Table II. Frames: x forward, y left, z up, written for an SRL on the RIGHT side; on the
# left it is mirrored in the sagittal plane (positions y -> -y, axes (x, y, z) -> (-x, y, -z)).
# Zero configuration: every link hangs straight down from the q1 pivot (the lower-limb standing
# posture, "total height between the harness and the ground about 1.0 m" = l1+l2+l3+l4).
# Values the paper leaves open are marked "assumption"; docs/paper_mapping.md gives the reasons.
name: srl_huo2025
source: "Huo et al., IEEE T-RO 2025, Sec. II-A, Fig. 2, Table II"
mount:                        # position of the q1 pivot relative to the human's pelvis frame
  forward: 0.0                # assumption: in the frontal plane of the hip joints
  lateral_clearance: 0.08     # assumption: beyond half the bitrochanteric width (motor module clears the hip)
  height_above_hip: 0.07      # assumption: above the pelvis; 1.75 m human -> pivot ~1.00 m above floor
joints:                       # proximal to distal; axis at zero configuration in the mount frame
  - {name: q1, axis: [-1, 0, 0], range_deg: [-30, 150], motor: mintasca_pr60_100_80}  # abduct the whole limb outward
  - {name: q2, axis: [0, -1, 0], range_deg: [-60, 150], motor: mintasca_pr60_100_80}  # lower mode: hip, + = forward
  - {name: q3, axis: [0, -1, 0], range_deg: [-135, 135], motor: tmotor_ak70_10}       # lower mode: knee
  - {name: q4, axis: [-1, 0, 0], range_deg: [-120, 120], motor: tmotor_ak70_10}       # distal deviation
motors:                       # Huo Table II
  tmotor_ak70_10:
    label: "TMotor AK70-10 (CubeMars)"
    mass: 0.521
    rated_torque: 8.3
    peak_torque: 24.8
    rated_speed_rpm: 310.0
    diameter: 0.083
    length: 0.050
    armature: 0.005           # assumption: reflected rotor inertia [kg m^2]
    damping: 0.1              # assumption: joint viscous friction [N m s/rad]
  mintasca_pr60_100_80:
    label: "MintaSCA QDD Pro-PR60-100-80"
    mass: 1.0
    rated_torque: 38.0
    peak_torque: 108.0
    rated_speed_rpm: 29.7
    diameter: 0.080
    length: 0.0657
    armature: 0.05            # assumption
    damping: 0.5              # assumption
link_tube:                    # carbon-fibre tube, Table II: 20.8 g per 0.1 m, density 1.65 g/cm^3
  linear_density: 0.208       # kg/m
  material_density: 1650.0    # kg/m^3
  outer_diameter: 0.025       # assumption; the inner diameter follows from the two densities
base:                         # waist harness and mounting bracket, carried by the pelvis
  mass: 1.6                   # assumption: brings the default design to Table II's 5.0 kg system mass
  size: [0.12, 0.04, 0.10]    # box (x, y, z) [m], centred on the pivot
end_effectors:
  gripper:                    # pneumatic soft gripper (upper-limb mode)
    label: "pneumatic soft gripper, ~150 kPa"
    mass: 0.15                # assumption
    shape: box
    size: [0.05, 0.05, 0.08]  # (x, y, z) [m]; its tip is the tool point
    friction: 1.0
  rubber_foot:                # high-friction rubber sphere (lower-limb mode)
    label: "high-friction rubber sphere"
    mass: 0.10                # assumption
    shape: sphere
    size: [0.03]              # radius [m]; the sphere is centred on the tool point
    friction: 1.5
modes:
  upper: {end_effector: gripper, locked_deg: {}}
  lower: {end_effector: rubber_foot, locked_deg: {q1: 0.0, q4: 0.0}}   # Huo §II-A-2b: q1, q4 locked
