# A hemiparetic user: the right side produces 40 % of healthy voluntary torque (assumption, in the
# range reported for the paretic side after stroke), the SRL is worn on the right.
height: 1.75
mass: 70.0
sex: male
impaired_side: right
strength_impaired: 0.4
strength_healthy: 1.0
anthropometry: anthropometry_winter2009
joints: joints
