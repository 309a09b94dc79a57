# Default human: a healthy adult male like the subjects of Huo et al. (2025) Table III
# (1.75-1.80 m, 60-75 kg); the SRL is worn on the right side.
height: 1.75
mass: 70.0
sex: male
impaired_side: right     # the side the SRL is mounted on and that strength_impaired applies to
strength_impaired: 1.0   # strength factor of the impaired side (1.0 = healthy)
strength_healthy: 1.0
anthropometry: anthropometry_winter2009
joints: joints
