# ros2 run prr_fts fts_evaluator --ros-args --params-file <this file>
fts_evaluator:
  ros__parameters:
    use_sim_time: true
    body_region: lower_arm   # ISO/TS 15066 region of the partner (bringup: the scenario's)
    output_json: ""          # all contacts written here at shutdown ("" = none)
    force_threshold: 0.0     # N: contact while |f| > this (0: any force; raise it for a noisy real sensor)
    sample_time: 0.001       # s
    future_tolerance: 0.2              # s a sample's stamp may lead the node's clock (> the /clock period)
