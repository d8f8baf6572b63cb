# ros2 run prr_estimation momentum_observer --ros-args --params-file <this file>
momentum_observer:
  ros__parameters:
    use_sim_time: true
    gain: [20.0, 20.0, 20.0]   # K_o (1/s): time constant 1/K_o = 50 ms (the paper)
    detection_gain: [200.0, 200.0, 200.0]  # gain of the detection residual (1/s)
    detection_filter: 200.0    # low-pass of the detection residual (1/s)
    coulomb_eps: 0.01          # rad/s, smoothing of sgn(qdot) in the friction model
    friction: true             # friction model in beta
    robot_params: ""           # model parameter file; empty: prr_model's robot.yaml
    future_tolerance: 0.2              # s a sample's stamp may lead the node's clock (> the /clock period)
    expected_joint_state_publisher: ""  # the only node publishing joint states ("": any one)
