# ros2 run prr_reaction clamping_classifier --ros-args --params-file <this file>
clamping_classifier:
  ros__parameters:
    use_sim_time: true
    model_dir: ""      # directory with clamp_fnn.npz and chain_fnn.npz; "" = the shipped networks
    input_timeout: 0.5         # wall s without estimates before saying the observer is lost
    future_tolerance: 0.2              # s a sample's stamp may lead the node's clock (> the /clock period)
    expected_estimate_publisher: momentum_observer  # the only node publishing estimates
