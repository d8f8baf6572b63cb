# ros2 run prr_sim fts_evaluator --ros-args --params-file <this file>
fts_evaluator:
  ros__parameters:
    use_sim_time: true
    scenario: ""             # take the body region from this scenario's contact partner
    body_region: lower_arm   # ISO/TS 15066 region when no scenario is given
    output_json: ""          # all contacts written here at shutdown ("" = none)
    force_threshold: 0.0     # N: contact while |f| > this (0: any force; raise it for a noisy real sensor)
    sample_time: 0.001       # s
    future_tolerance: 0.2              # s a sample's stamp may lead the node's clock (> the /clock period)
