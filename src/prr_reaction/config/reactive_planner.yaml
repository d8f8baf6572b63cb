# ros2 run prr_reaction reactive_planner --ros-args --params-file <this file>
reactive_planner:
  ros__parameters:
    use_sim_time: true
    scenario: free_motion              # start pose and task come from the scenario
    stiffness: [2000.0, 2000.0, 85.0]  # nominal K_d (N/m, N/m, N m/rad), the paper's
    damping_ratio: [1.0, 1.0, 1.0]     # D_xi
    sample_time_ns: 1000000
