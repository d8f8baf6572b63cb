# ros2 run prr_reaction reactive_planner --ros-args --params-file <this file>
# `bringup --scenario NAME` sets the task and the reaction parameters from the scenario
# (prr_reaction.task.planner_parameters); a scenario's `reaction:` keys are these names.
reactive_planner:
  ros__parameters:
    use_sim_time: true
    # the task: start_pose [x m, y m, x_r deg] (default: the robot's home pose) and
    # waypoints [x, y, x_r deg, ...] flat in threes (none: hold the start pose)
    speed: 0.25                        # m/s
    angular_speed_deg: 60.0            # deg/s
    acceleration: 2.0                  # m/s^2
    jerk: 100.0                        # m/s^3
    strategy: retraction               # none | zero_g | retraction |
                                       # structure_opening | retraction_opening | retraction_measured
    stiffness: [2000.0, 2000.0, 85.0]  # nominal K_d (N/m, N/m, N m/rad), the paper's
    damping_ratio: [1.0, 1.0, 1.0]     # D_xi
    sample_time_ns: 1000000
    eps_r: [10.0, 10.0, 1.0]           # reaction thresholds (N, N, N m), the paper's
    eps_g: [40.0, 40.0, 4.0]           # zero-g thresholds = 4 eps_r
    d_react: 0.05                      # retraction distance (m)
    gamma_deg: 5.0                     # structure opening angle |gamma|
    reaction_stiffness: [2000.0, 2000.0, 85.0]   # K~ during and after a reaction
    release: [3.0, 3.0, 0.3]           # force below this for `dwell` s ends the hold
    dwell: 0.3                         # s quiet before the hold is released
    escalation_time: 0.03              # s a contact may last after a reaction step before the next
    max_escalations: 6                 # ladder steps per contact: retraction, opening, zero-g, ...
    min_opening_deg: 0.5               # least elbow opening of structure opening, else + retraction
    onset_lookback: 0.05               # s before detection: the onset pose (SO's translation target)
    max_lead: 0.005                    # m the task set-point may lead the measured pose
    classify_delay: 0.005              # s after detection: the sample whose class decides the opening
    line_of_action: auto               # retraction direction: auto (the detecting signal) | residual (F^_fast) | estimate (F^_ext, the paper's)
    refine_delay: 0.005                # s after detection: the first retraction follows the line of action again (0: never)
    reaction_speed: 0.5                # m/s, reaction trajectories' limits
    reaction_acceleration: 20.0        # m/s^2
    reaction_jerk: 10000.0             # m/s^3
    detection_mode: residual           # residual (ours) | per_axis (the paper's eps_r on F^_ext)
    detection_wrench: [3.03, 2.88, 0.25]     # thresholds of the detection residual (N, N, N m)
    detection_joint: [0.92, 0.97, 1.15]      # ... at the active joints (N m)
    detection_speed_gain: 0.0          # threshold growth per m/s of platform speed
    detection_accel_gain: 0.2          # threshold growth per m/s^2 of desired acceleration
    detection_accel_memory: 0.03       # s the acceleration envelope decays with
    detection_friction_gain: 1.0       # threshold growth at a joint at rest
    detection_friction_width: 0.02     # rad/s joint speed above which that growth is 0
    detection_friction_memory: 0.03    # s the at-rest envelope decays with
    detection_release_ratio: 0.5       # quiet below this fraction of the thresholds
    sync: lockstep                     # lockstep: wait for a live classifier; latest: real time
    classifier_timeout: 0.2            # wall s (lockstep: with the classifier gone) to wait for a class
    input_timeout: 0.5         # wall s without estimates before saying the observer is lost
    future_tolerance: 0.2              # s a sample's stamp may lead the node's clock (> the /clock period)
    expected_estimate_publisher: momentum_observer  # the only node publishing estimates
    expected_classification_publisher: clamping_classifier  # the only one classifying
