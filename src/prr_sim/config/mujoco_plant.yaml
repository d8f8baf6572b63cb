# ros2 run prr_sim mujoco_plant --ros-args --params-file config/mujoco_plant.yaml
mujoco_plant:
  ros__parameters:
    use_sim_time: false        # the plant is the clock
    scenario: free_motion      # shipped scenario name or a YAML path
    mode: lockstep             # lockstep | realtime
    lockstep_timeout: 1.0      # wall s with the controller gone (DDS liveliness) before zero torque
    resend_interval: 0.25      # lockstep: wall s between re-sends of an unanswered sample
    startup_timeout: 60.0      # wall s to wait for the first command (0: forever)
    stall_timeout: 120.0       # lockstep: wall s a sample may stay unanswered with the controller alive (0: forever)
    command_timeout: 0.005     # realtime: wall s without a command before zero torque
    max_command_age: 20        # realtime: samples a held command may lag before zero torque
    duration: -1.0             # simulated s (-1: the scenario's, 0: forever)
    realism: true              # encoder quantization, torque noise, friction error, cogging
    seed: -1                   # -1: the scenario's seed
    publish_ground_truth: true
    clock_period: 10           # samples between /clock messages (10: 100 Hz)
    min_subscribers: 0         # joint-state subscribers to wait for before the first step
    min_clock_subscribers: 0   # /clock subscribers to wait for (bringup: the graph's other sim-time nodes)
    clock_wait: 10.0           # wall s to wait for them before stepping without them (warned)
    expected_command_publisher: impedance_controller  # the only node commanding torques ("": any one)
