# ros2 run prr_control impedance_controller --ros-args --params-file <this file>
impedance_controller:
  ros__parameters:
    use_sim_time: true
    sync: lockstep               # lockstep: wait for the sample's set-point | latest: real time
    setpoint_timeout: 0.5        # wall s without a set-point (lockstep: with the planner gone) before zero-g
    startup_timeout: 30.0        # wall s to wait for the very first set-point
    compensate_coriolis: true
    compensate_gravity: true
    compensate_inertia: true
    compensate_friction: true
    zero_g_friction: false       # friction compensation in zero-g mode
    coulomb_eps: 0.01            # rad/s
    torque_limit: 100.0          # N m per active joint
    max_stiffness: [20000.0, 20000.0, 1000.0]   # largest stiffness a set-point may ask for
    robot_params: ""
    future_tolerance: 0.2              # s a sample's stamp may lead the node's clock (> the /clock period)
    expected_joint_state_publisher: ""  # the only node publishing joint states ("": any one)
    expected_setpoint_publisher: reactive_planner  # the only node publishing set-points
