"""Topic names of the prr graph, with their message types and QoS profiles.

The names are relative, as ROS nodes' are by convention: a node in namespace ``/left``
(``--ros-args -r __ns:=/left``, or a launch namespace) publishes ``prr/joint_states`` as
``/left/prr/joint_states``, so one namespace moves the whole graph. ``CLOCK`` is absolute:
rclpy's time source reads ``/clock`` whatever the namespace, so a graph beside another
remaps it to its own (``-r /clock:=/left/clock``, :func:`clock_of`). ``/diagnostics``
stays global too, as ROS's aggregators expect (``prr_runtime.node_tools.DIAGNOSTICS``).
:func:`resolve` gives the fully qualified name of a graph name, :func:`graph_name` the way
back (for bags and the graph API, which use fully qualified names).

Stamps are simulated time; all quantities are SI (m, rad, s, N, N m).

- ``CLOCK`` (rosgraph_msgs/Clock): simulated time.
- ``JOINT_STATES`` (sensor_msgs/JointState): all 6 joints in ``JOINT_NAMES`` order; position
  [rad], velocity [rad/s], effort [N m] (measured motor torque of the active joints, 0 for the
  elbows).
- ``JOINT_COMMAND`` (sensor_msgs/JointState): name = ``ACTIVE_JOINT_NAMES``, effort [N m] only.
- ``GT_PLATFORM_POSE`` (geometry_msgs/PoseStamped, world): true platform pose.
- ``GT_PLATFORM_TWIST`` (geometry_msgs/TwistStamped, world): true platform twist.
- ``GT_CONTACT_WRENCH`` (geometry_msgs/WrenchStamped, fts): the wrench the robot exerts on the
  contact partner, full 6-vector.
- ``EST_PLATFORM_POSE`` (geometry_msgs/PoseStamped, world): estimated platform pose.
- ``EST_PLATFORM_TWIST`` (geometry_msgs/TwistStamped, world): estimated platform twist.
- ``EST_EXTERNAL_WRENCH`` (geometry_msgs/WrenchStamped, platform_aligned): estimated external
  wrench ``F^_ext = (f_x, f_y, m_z)``.
- ``EST_DETECTION_WRENCH`` (geometry_msgs/WrenchStamped, platform_aligned): the observer's
  detection residual F^_fast (faster and noisier than ``EST_EXTERNAL_WRENCH``).
- ``EST_DETECTION_JOINT_TORQUE`` (sensor_msgs/JointState): name = ``ACTIVE_JOINT_NAMES``,
  effort [N m] only: the detection residual at the active joints, tau^_fast.
- ``EST_ESTIMATE`` (prr_msgs/Estimate, world / platform_aligned): all of the above of one
  sample in one message, for the nodes that need all of it (classifier, planner): one
  message and one callback per sample instead of five. Not among the recorder's default
  topics (``RECORDED``): a bag holds the standard topics above, which carry the same values
  but for its ``joint_velocity`` (the joint rates of the estimated twist).
- ``DESIRED_TRAJECTORY`` (prr_msgs/ImpedanceSetpoint, world): the desired platform pose,
  twist and acceleration at the header stamp with the controller mode, stiffness and damping
  ratio (see ``convert.setpoint_to_msg``).
- ``CLASSIFICATION`` (prr_msgs/Classification): collision or clamping, the clamped chain, the
  networks' probabilities and the line of action's distances d_i for the sample of the header
  stamp.
- ``PLANNER_EVENTS`` (prr_msgs/PlannerEvent): detection, reaction start, opening, escalation,
  zero-g, release, resume, degraded, hold moved, with their target pose, wrench and counts,
  stamped with the sample whose estimate triggered them.
- ``RESUME_SERVICE`` (std_srvs/Trigger): continue the task after a reaction.
- ``REARM_SERVICE`` (std_srvs/Trigger): the hardware bridge leaves its latched safe state.
- ``CONTACT_METRICS`` (prr_msgs/ContactMetrics): one message per contact from the FTS
  evaluator (start, detection, reaction start, end, peak force and time, ISO limit, released).
"""

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from prr_msgs.msg import Classification, ContactMetrics, Estimate, ImpedanceSetpoint, PlannerEvent
from prr_msgs_py.qos import CLOCK_QOS, COMMAND_QOS, EVENT_QOS, STATE_QOS

CLOCK = "/clock"
JOINT_STATES = "prr/joint_states"
JOINT_COMMAND = "prr/joint_torque_command"
GT_PLATFORM_POSE = "prr/ground_truth/platform_pose"
GT_PLATFORM_TWIST = "prr/ground_truth/platform_twist"
GT_CONTACT_WRENCH = "prr/ground_truth/contact_wrench"
EST_PLATFORM_POSE = "prr/estimation/platform_pose"
EST_PLATFORM_TWIST = "prr/estimation/platform_twist"
EST_EXTERNAL_WRENCH = "prr/estimation/external_wrench"
EST_DETECTION_WRENCH = "prr/estimation/detection_wrench"
EST_DETECTION_JOINT_TORQUE = "prr/estimation/detection_joint_torque"
EST_ESTIMATE = "prr/estimation/estimate"
DESIRED_TRAJECTORY = "prr/planner/desired_trajectory"
CLASSIFICATION = "prr/reaction/classification"
PLANNER_EVENTS = "prr/planner/events"
RESUME_SERVICE = "prr/planner/resume"
REARM_SERVICE = "prr/hardware_bridge/rearm"
CONTACT_METRICS = "prr/evaluation/contact_metrics"

TOPIC_TYPES: dict[str, type] = {
    CLOCK: Clock,
    JOINT_STATES: JointState,
    JOINT_COMMAND: JointState,
    GT_PLATFORM_POSE: PoseStamped,
    GT_PLATFORM_TWIST: TwistStamped,
    GT_CONTACT_WRENCH: WrenchStamped,
    EST_PLATFORM_POSE: PoseStamped,
    EST_PLATFORM_TWIST: TwistStamped,
    EST_EXTERNAL_WRENCH: WrenchStamped,
    EST_DETECTION_WRENCH: WrenchStamped,
    EST_DETECTION_JOINT_TORQUE: JointState,
    EST_ESTIMATE: Estimate,
    DESIRED_TRAJECTORY: ImpedanceSetpoint,
    CLASSIFICATION: Classification,
    PLANNER_EVENTS: PlannerEvent,
    CONTACT_METRICS: ContactMetrics,
}

TOPIC_QOS: dict[str, QoSProfile] = {
    CLOCK: CLOCK_QOS,
    JOINT_STATES: STATE_QOS,
    JOINT_COMMAND: COMMAND_QOS,
    GT_PLATFORM_POSE: STATE_QOS,
    GT_PLATFORM_TWIST: STATE_QOS,
    GT_CONTACT_WRENCH: STATE_QOS,
    EST_PLATFORM_POSE: STATE_QOS,
    EST_PLATFORM_TWIST: STATE_QOS,
    EST_EXTERNAL_WRENCH: STATE_QOS,
    EST_DETECTION_WRENCH: STATE_QOS,
    EST_DETECTION_JOINT_TORQUE: STATE_QOS,
    EST_ESTIMATE: STATE_QOS,
    DESIRED_TRAJECTORY: COMMAND_QOS,
    CLASSIFICATION: STATE_QOS,
    PLANNER_EVENTS: EVENT_QOS,
    CONTACT_METRICS: EVENT_QOS,
}

RECORDED: tuple[str, ...] = tuple(t for t in TOPIC_TYPES if t != EST_ESTIMATE)
"""The topics a recorder takes when none are named: the graph's, but for ``EST_ESTIMATE``,
whose values the standard estimate topics carry (name it to record it too)."""

VISUALIZATION = "prr/visualization"
"""visualization_msgs/MarkerArray in ``FRAME_WORLD`` from the visualizer (``prr_sim``): the
robot, the partner, the line of action and the force, the classified chain, the planner's
phase, the desired pose and the reaction target (``prr_viz.markers``), at its ``rate``
parameter. No node of the graph consumes it, so it is not among ``TOPIC_TYPES``: the
recorder's default set and the recorder's wait for publishers stay those of the graph."""
VISUALIZATION_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""RELIABLE, so both RViz's reliable and Foxglove's best-effort subscriptions match; a few
frames of slack, and VOLATILE: a late viewer waits at most one period for a fresh frame."""


def display_topics() -> dict[str, tuple[type, QoSProfile]]:
    """``{topic: (type, QoS)}`` of the topics for people (``VISUALIZATION``), not in
    ``TOPIC_TYPES``; a recorder takes them when they are named (``prr_bag record TOPIC``)."""
    from visualization_msgs.msg import MarkerArray

    return {VISUALIZATION: (MarkerArray, VISUALIZATION_QOS)}


def resolve(name: str, namespace: str = "/") -> str:
    """The fully qualified name of topic or service ``name`` in ``namespace``, as rcl
    expands it (no remapping): an absolute name stays, a relative one gets the namespace.
    ``resolve(JOINT_STATES, "/left") == "/left/prr/joint_states"``."""
    if name.startswith("/"):
        return name
    if not namespace.startswith("/"):
        namespace = "/" + namespace
    return f"{namespace.rstrip('/')}/{name}"


def clock_of(namespace: str) -> str:
    """The clock topic of the graph in ``namespace``: ``/clock`` at the root, else
    ``/<namespace>/clock`` (what its ``/clock`` is remapped to)."""
    return resolve(CLOCK.lstrip("/"), namespace)


def graph_name(resolved: str, namespace: str = "/") -> str | None:
    """The graph's name (a ``TOPIC_TYPES`` or display key, or a service) whose
    fully qualified name in ``namespace`` is ``resolved``, or None for another topic.
    The namespace's own clock (:func:`clock_of`) is ``CLOCK``."""
    if resolved == clock_of(namespace):
        return CLOCK
    for name in (*TOPIC_TYPES, VISUALIZATION, RESUME_SERVICE, REARM_SERVICE):
        if resolve(name, namespace) == resolved:
            return name
    return None
