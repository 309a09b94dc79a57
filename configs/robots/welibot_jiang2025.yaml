# WELiBot (Jiang et al., Robotica 2025): a 4R-5R parallel mechanism on an arc guide rail.
# Frame O-XYZ of the paper's Fig. 4/6: origin at the rail centre, Z along the slider axes s_11 = s_12 (up),
# X along OA_1 at theta_11 = 0. Link lengths and alpha: Table I. Everything else is an assumption
# (docs/paper_mapping.md gives the reasons); the paper lists motors (Table II) but no gear ratios or masses.
name: welibot_jiang2025
source: "Jiang et al., Robotica 2025, Table I (geometry); masses, rail radius and torque limits assumed"
l11: 0.266          # O -> A_1 [m]  (Table I)
l21: 0.250          # A_1 -> B_1 [m]
l31: 0.250          # B_1 -> C_1 [m]
l12: 0.280          # O -> A_2 [m]
l22: 0.280          # A_2 -> B_2 [m]
l32: 0.280          # B_2 -> C_2 [m]
le: 0.037           # offset of P from the lines OC_1 and A_2C_2 [m]
alpha_deg: 30.0     # angle between OC_1 and A_2C_2 [deg]
rail_radius: 0.20   # assumption: radius of the slider contact S_i on the rail (moments about O do not depend on it)
rail_arc_deg: [-15.0, 150.0]   # assumption: slider travel; the prototype's quarter arc cannot hold the paper's own
                               # assist path (its slider 2 needs ~100 deg, see docs), so the default is a longer arc
min_slider_gap_deg: 0.0        # sliders treated as points (paper §3.3); theta_11 < theta_12 always
masses:             # assumption: aluminium links ~0.1 kg, sliders with gear motors, the cuff; total moving 1.5 kg
  SA1: 0.40         # slider 1 with its drive and the A_1 motor (MS-555VC)
  AB1: 0.12
  BC1: 0.10
  SA2: 0.30         # slider 2 with its drive (RS-385PH)
  AB2: 0.10
  BC2: 0.10
  E:   0.15         # end-effector bracket and arm cuff (CoM at P, as eq. 43 writes the load)
torque_limits:      # assumption: continuous gearmotor torques [N m] (about O for the sliders, about s_21 for A_1)
  slider1: 12.0
  A1: 15.0
  slider2: 12.0
