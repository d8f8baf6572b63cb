# ros2 run prr_viz visualizer --ros-args --params-file <this file>
visualizer:
  ros__parameters:
    use_sim_time: true
    scenario: ""             # draw this scenario's contact partner ("" = none)
    rate: 30.0               # Hz of /prr/visualization, steady wall clock (live: ros2 param set)
    force_scale: 0.005       # m of force arrow per N
    min_force: 3.0           # N: below, no line of action, force arrow or clamp highlight
