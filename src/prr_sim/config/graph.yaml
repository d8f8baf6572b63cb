# The node graph, one entry per node: drives `ros2 run prr_sim bringup` here and
# `ros2 launch prr_sim prr_graph.launch.py` on a Jazzy install. Each node gets its
# package's config/<executable>.yaml; `scenario` goes to the nodes that list it.
nodes:
  - package: prr_sim
    executable: mujoco_plant
    scenario: true
  - package: prr_estimation
    executable: momentum_observer
  - package: prr_control
    executable: impedance_controller
  - package: prr_reaction
    executable: clamping_classifier
  - package: prr_reaction
    executable: reactive_planner
    scenario: true
  - package: prr_sim
    executable: fts_evaluator
    scenario: true
