# The node graph, one entry per node: drives `ros2 run prr_sim bringup` here and
# `ros2 launch prr_sim prr_graph.launch.py` on a Jazzy install. Each node gets its
# package's config/<executable>.yaml; `scenario` goes to the nodes that list it.
# `plugin` is a node's class (module:Class) for composing it into a container process.
nodes:
  - package: prr_sim
    executable: mujoco_plant
    scenario: true
  - package: prr_estimation
    executable: momentum_observer
    plugin: prr_estimation.observer_node:ObserverNode
  - package: prr_control
    executable: impedance_controller
    plugin: prr_control.controller_node:ControllerNode
  - package: prr_reaction
    executable: clamping_classifier
    plugin: prr_reaction.classifier_node:ClassifierNode
  - package: prr_reaction
    executable: reactive_planner
    plugin: prr_reaction.planner_node:PlannerNode
    scenario: true
  - package: prr_sim
    executable: fts_evaluator
    plugin: prr_sim.fts_node:FtsNode
    scenario: true

# The nodes composed into one process (`ros2 run prr_sim prr_container`), one executor: on
# two cores a message between them costs no process wake-up. `bringup --separate` (and
# load_graph(compose=False)) starts every node in its own process instead.
container:
  name: prr_container
  nodes: [momentum_observer, impedance_controller, clamping_classifier, reactive_planner, fts_evaluator]
