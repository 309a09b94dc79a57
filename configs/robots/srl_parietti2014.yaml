# Parietti & Asada (2014) bracing model, Appendix C and §IV-C (half of the human-machine system,
# sagittal plane). Angles: alpha_1H at the ankle from the +x axis, alpha_2H at the knee relative to
# the shank, beta_torso of the torso from the +x axis (Fig. 3).
source: "Parietti & Asada 2014, Appendix C, Sec. IV-C, Table I"
srl_links: [0.4, 0.4]            # l_1R (wrist-elbow), l_2R (elbow-shoulder) [m]
srl_tau_max: [30.0, 40.0, 70.0]  # wrist, elbow, shoulder [N m]
human_links: [0.5, 0.5]          # l_1H (ankle-knee), l_2H (knee-hip) [m]
d_w: 0.15                        # distance from the hip to the torso CoM [m]
mass_total: 40.0                 # human + SRL base, half system [kg]
mass_human: 32.5                 # [kg]
posture_deg: {alpha_1H: 150.0, alpha_2H: -100.0, beta_torso: 120.0}
g: 9.81
paper_table1:                    # Table I: tau_1H (ankle), tau_2H (knee), tau_3H (hip) [N m], ||tau_H||^2
  human_only: {tau_h: [-59.0, 79.0, -24.0], tau_h_sq_norm: 10298.0}
  exoskeleton: {tau_h: [-43.0, 57.0, 0.0], tau_h_sq_norm: 5098.0}
  srl: {tau_h: [-10.0, 34.0, -29.0], tau_h_sq_norm: 2097.0}
