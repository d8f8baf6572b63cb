# The node graph, one entry per node: drives `ros2 run prr_bringup bringup` here and
# `ros2 launch prr_bringup prr_graph.launch.py` on a Jazzy install. Each node gets its
# package's config/<executable>.yaml; the nodes with `scenario: true` get the scenario's
# parameters (prr_bringup.expand: the plant and visualizer its name, the planner its task
# and reaction, the FTS evaluator its body region).
# `plugin` is a node's class (module:Class) for composing it into a container process.
nodes:
  - package: prr_sim
    executable: mujoco_plant
    plugin: prr_sim.plant_node:PlantNode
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
  - package: prr_fts
    executable: fts_evaluator
    plugin: prr_fts.fts_node:FtsNode
    scenario: true
  # Markers for RViz and Foxglove (/prr/visualization). `optional`: started only on request
  # (load_graph(visualize=True)), as its own process: it consumes the graph's topics and
  # publishes nothing the graph reads, and its readers cost the plant's writers CPU.
  - package: prr_viz
    executable: visualizer
    plugin: prr_viz.visualizer_node:VisualizerNode
    scenario: true
    optional: true

# The real robot (`bringup --hardware`, load_graph(hardware=...)): the UDP bridge to the
# real-time target takes mujoco_plant's place, in its container (`--separate`: its own
# process), beside the controller, the way ros2_control runs the hardware interface and
# the controllers in one real-time process: a joint state reaches the controller, and its
# command the bridge, without a DDS hop.
hardware:
  package: prr_hardware
  executable: hardware_bridge
  plugin: prr_hardware.bridge_node:BridgeNode
  replaces: mujoco_plant

# Processes that compose several nodes (`ros2 run prr_bringup prr_container`), each with one
# executor and intra-process delivery (prr_runtime.intra): a message between two nodes of
# one process costs no DDS round trip, and every topic still goes out on DDS to other
# processes. Two processes for two cores, cut where the fewest messages cross:
# - prr_loop: the plant, the controller and the FTS evaluator. The plant drives it (its
#   lockstep loop spins the others), the controller answers each joint state inside it.
# - prr_estimation: observer, classifier and planner, with the recorder when recording
#   (`bringup --record BAG`, the demo): its joint state comes in, its set-point goes out,
#   and the estimation of sample k runs while the plant steps to k + 1.
# Order is delivery order within a process. `bringup --separate` (and
# load_graph(compose=False)) starts every node in its own process; `--hardware` puts the
# bridge, its own process, in the plant's place. A container's `nice: N` (0-19) lowers its
# CPU priority; `fifo: P` (1-99, off unless given) runs it under SCHED_FIFO (needs root or
# CAP_SYS_NICE; see prr_bringup.container).
containers:
  - name: prr_loop
    nodes: [mujoco_plant, impedance_controller, fts_evaluator]
  - name: prr_estimation
    nodes: [momentum_observer, clamping_classifier, reactive_planner]
    record: true
    nice: 5  # yields a core to prr_loop when both want one (real time: the loop's deadline)
