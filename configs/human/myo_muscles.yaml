# Musculoskeletal EMG proxy (srl_gym/musculoskeletal.py): how the srl_gym human maps onto MyoSuite's models
# (myo-sim package): MyoLeg (Rajagopal et al. 2016, IEEE TBME 63:2068, converted to MuJoCo by MyoSuite) and
# MyoArm (Holzbaur et al. 2005 / Saul et al. 2015 upper limb + MyoHand, converted by MyoSuite).
# Joint names are written without the side suffix; MyoLeg muscles and coordinates carry _r / _l, MyoArm (right
# arm only) none (the left arm uses the right-arm model: srl_gym's joint conventions are mirror-symmetric, so the
# same angles and torques mean the same anatomical motion on both sides).
# coordinates: srl_gym joint -> [MyoSuite coordinate, sign]; MyoSuite angle = sign x srl_gym angle.
# shoulder: the three srl_gym shoulder hinges (flex, abd, rot) become the MyoArm humerus orientation, decomposed
#   into the model's Y-X-Y sequence [plane of elevation, elevation, axial rotation].
# locked_deg: MyoSuite coordinates with no srl_gym counterpart held at this angle [deg]; every other coordinate
#   that is neither mapped nor coupled by an equality constraint is held at the model's reference (0).
# length_segments: srl_gym segments whose summed length over the model's (joint centre to joint centre, listed as
#   MyoSuite joint pairs) sets the limb's length scale.
# groups: named muscle groups (keys shared with configs/human/muscles.yaml where both models have the muscle) ->
#   the MyoSuite muscles that make them up; a group's activation is the max-isometric-force-weighted mean.
reference_mass: 75.0   # kg, the body mass the models' muscle forces stand for (see docs/paper_mapping.md)
legs:
  model: myolegs
  sides: [right, left]
  coordinates:
    hip_flex:   [hip_flexion, 1]
    hip_abd:    [hip_adduction, -1]
    knee_flex:  [knee_angle, 1]
    ankle_flex: [ankle_angle, 1]
  locked_deg: {hip_rotation: 0.0, subtalar_angle: 0.0, mtp_angle: 0.0}
  length_segments: [thigh, shank]
  model_segments: [[hip_flexion, knee_angle], [knee_angle, ankle_angle]]
  groups:
    soleus: [soleus]
    medial_gastrocnemius: [gasmed]
    lateral_gastrocnemius: [gaslat]
    tibialis_anterior: [tibant]
    tibialis_posterior: [tibpost]
    peroneus_longus: [perlong]
    vastus_lateralis: [vaslat]
    vastus_medialis: [vasmed]
    vastus_intermedius: [vasint]
    vasti: [vaslat, vasmed, vasint]
    rectus_femoris: [recfem]
    hamstrings: [bflh, bfsh, semimem, semiten]
    biceps_femoris: [bflh, bfsh]
    semitendinosus: [semiten]
    semimembranosus: [semimem]
    gluteus_maximus: [glmax1, glmax2, glmax3]
    gluteus_medius: [glmed1, glmed2, glmed3]
    gluteus_minimus: [glmin1, glmin2, glmin3]
    iliopsoas: [iliacus, psoas]
    adductors: [addbrev, addlong, addmagDist, addmagIsch, addmagMid, addmagProx]
    gracilis: [grac]
    sartorius: [sart]
    tensor_fasciae_latae: [tfl]
arm:
  model: myoarm_r
  sides: [right]
  shoulder: [elv_angle, shoulder_elv, shoulder_rot]
  coordinates:
    elbow_flex: [elbow_flexion, 1]
    wrist_flex: [flexion, 1]
  # the srl_gym forearm has no pronation/supination joint: its zero posture has the palms forward, which is
  # MyoArm's pro_sup = -90 deg (full supination; 0 is the thumb-forward neutral posture)
  locked_deg: {pro_sup: -90.0, deviation: 0.0}
  length_segments: [upper_arm, forearm]
  model_segments: [[shoulder_elv, elbow_flexion], [elbow_flexion, flexion]]
  groups:
    anterior_deltoid: [DELT1]
    middle_deltoid: [DELT2]
    posterior_deltoid: [DELT3]
    supraspinatus: [SUPSP]
    infraspinatus: [INFSP]
    subscapularis: [SUBSC]
    teres_minor: [TMIN]
    teres_major: [TMAJ]
    pectoralis_major: [PECM1, PECM2, PECM3]
    latissimus_dorsi: [LAT1, LAT2, LAT3]
    coracobrachialis: [CORB]
    biceps_brachii: [BIClong, BICshort]
    brachialis: [BRA]
    brachioradialis: [BRD]
    triceps: [TRIlong, TRIlat, TRImed]
    anconeus: [ANC]
    wrist_flexors: [FCR, FCU, PL]
    wrist_extensors: [ECRL, ECRB, ECU]
