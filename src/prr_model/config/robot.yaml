# IMES planar 3-RRR parallel robot: the single source of truth for every model of it.
# The MuJoCo plant (prr_sim), the kinematics and the dynamics (prr_model) are all built
# from this file. SI units, angles in degrees where the key says _deg, world frame
# REP 103 (x, y in the robot plane, z up, gravity along -z, i.e. normal to the plane).
name: imes_3rrr
chains:
  # One entry per kinematic chain i = 1, 2, 3.
  - base: [0.6877, 0.0]          # A_i, active joint position in world (m)
    psi_deg: 90.0                # base frame angle psi_i
    beta_deg: 0.0                # platform coupling angle beta_i
    link1_length: 0.58152        # active joint to elbow (m), identified
    link2_length: 0.62002        # elbow to coupling joint (m), identified
    active_viscous: 0.001652     # N m s/rad
    active_coulomb: 0.5650       # N m
    elbow_viscous: 0.0983        # N m s/rad
    elbow_coulomb: 0.0           # N m
  - base: [-0.3541, 0.5948]
    psi_deg: 210.7631
    beta_deg: 120.0
    link1_length: 0.58121
    link2_length: 0.61964
    active_viscous: 0.000761
    active_coulomb: 0.6447
    elbow_viscous: 0.2236
    elbow_coulomb: 0.0381
  - base: [-0.3283, -0.5801]
    psi_deg: 330.4901
    beta_deg: 240.0
    link1_length: 0.58215
    link2_length: 0.61975
    active_viscous: 0.001072
    active_coulomb: 0.5904
    elbow_viscous: 0.0586
    elbow_coulomb: 0.0
platform:
  coupling_radius: 0.107         # coupling joints on this circle around the centre (m)
  mass: 0.642                    # kg; Izz = m r^2 / 2 with r = coupling_radius
  contact_radius: 0.13           # outer radius of the platform disc for contacts (m)
inertia:
  # Symmetric chains (the paper: symmetric leg parameters except friction).
  link1_mass: 2.272              # kg
  link1_com: 0.29                # centre of mass from the active joint (m)
  link1_nominal_length: 0.5816   # Izz about the COM = m l^2 / 12 with this length
  link2_mass: 0.75
  link2_com: 0.311               # centre of mass from the elbow (m)
  link2_nominal_length: 0.6198
  nominal_base_radius: 0.6829    # m, informative
geometry:
  link_radius: 0.025             # capsule radius of the links for contacts (m)
gravity: [0.0, 0.0, -9.81]       # world frame; the robot plane is horizontal
actuation:
  sample_time: 0.001             # s, 1 kHz torque control
  torque_limit: 100.0            # N m per active joint (not published; drive current scaling)
  motor_encoder_bits: 20         # counts per revolution = 2**bits
  elbow_encoder_counts: 14400    # counts per revolution
working_mode:
  elbow_sign: 1                  # q_p,i > 0 (about +122 deg at the home pose)
home_pose: [0.0, 0.0, 0.0]       # x, y (m), x_r (deg)
workspace:
  # Experiment workspace and the margins kept from singularities and self-collision.
  max_translation: 0.35          # |x_t| (m)
  max_rotation_deg: 29.0         # |x_r|
  active_min_deg: -35.0
  active_max_deg: 150.0
  min_type1_measure: 0.10        # min_i |sin q_p,i| (serial singularity, stretched chain)
  min_type2_measure: 0.05        # |det| of the normalised parallel-singularity matrix
  min_link_distance: 0.05        # between links of different chains (m)
