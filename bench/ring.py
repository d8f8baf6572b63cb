"""A bare rclpy ring with the graph's topology and no work: the middleware's floor.

Roles: plant -> (observer -> planner) and (controller); the controller
answers when it has the plant's sample and the planner's set-point of the same stamp,
the plant sends the next sample when it has the command. Same message types as the graph.
With ``--full`` the plant also publishes a ground-truth wrench, and the roles classifier
(estimate -> class -> planner), fts (ground truth, estimate) and recorder (every topic,
raw) make the 7 processes of the whole graph. ``--executor`` picks rclpy's stock
SingleThreadedExecutor or the EventsExecutor the prr nodes use. ``--role`` takes a
comma-separated list: those roles are nodes of one process on one executor, as the graph's
``prr_container`` composes its nodes (the plant, if among them, drives the process), and
``--intra`` gives them the graph's intra-process delivery (``prr_runtime.intra``).

    python bench/ring.py --role plant --samples 5000    (and the other roles)
    python bench/ring.py --role observer,planner,controller
"""

from __future__ import annotations

import argparse
import time

import rclpy
import rclpy.executors
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

Q = 100
BUS = None  # prr_runtime.intra.Bus with --intra: roles of one process talk by direct calls


def _pub(node, kind, topic):
    if BUS is not None:
        return BUS.publisher(node, kind, topic, _qos())
    return node.create_publisher(kind, topic, Q)


def _sub(node, kind, topic, cb, raw=False):
    if BUS is not None:
        return BUS.subscription(node, kind, topic, cb, _qos(), raw)
    return node.create_subscription(kind, topic, cb, Q, raw=raw)


def _qos():
    from rclpy.qos import QoSProfile

    return QoSProfile(depth=Q)


def _spin(ex) -> None:
    from rclpy.task import Future

    never = Future()
    try:
        while rclpy.ok():
            ex.spin_until_future_complete(never, timeout_sec=0.2)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


ROLES = ("plant", "observer", "planner", "controller", "classifier", "fts", "recorder")


def _relay(node, in_type, src: str, dst: str) -> None:
    """Answer each message on ``src`` with a WrenchStamped of its stamp on ``dst``."""
    pub = _pub(node, WrenchStamped, dst)
    out = WrenchStamped()

    def on_msg(m):
        out.header.stamp = m.header.stamp
        pub.publish(out)

    _sub(node, in_type, src, on_msg)


def _observer(node) -> None:
    _relay(node, JointState, "/ring/js", "/ring/est")


def _planner(node) -> None:
    pub = _pub(node, MultiDOFJointTrajectory, "/ring/sp")
    out = MultiDOFJointTrajectory()

    def on_est(m):
        out.header.stamp.nanosec = m.header.stamp.nanosec + 1
        pub.publish(out)
        if m.header.stamp.nanosec == 0:
            out.header.stamp.nanosec = 0
            pub.publish(out)

    _sub(node, WrenchStamped, "/ring/est", on_est)
    _sub(node, WrenchStamped, "/ring/cls", lambda m: None)


def _classifier(node) -> None:
    _relay(node, WrenchStamped, "/ring/est", "/ring/cls")


def _fts(node) -> None:
    _sub(node, WrenchStamped, "/ring/gt", lambda m: None)
    _sub(node, WrenchStamped, "/ring/est", lambda m: None)


def _recorder(node) -> None:
    for topic, kind in (
        ("/ring/js", JointState),
        ("/ring/gt", WrenchStamped),
        ("/ring/est", WrenchStamped),
        ("/ring/cls", WrenchStamped),
        ("/ring/sp", MultiDOFJointTrajectory),
        ("/ring/cmd", JointState),
    ):
        _sub(node, kind, topic, lambda m: None, raw=True)


def _controller(node) -> None:
    pub = _pub(node, JointState, "/ring/cmd")
    out = JointState()
    have = {"js": set(), "sp": set()}

    def maybe(k):
        if k in have["js"] and k in have["sp"]:
            have["js"].discard(k)
            have["sp"].discard(k)
            out.header.stamp.nanosec = k
            pub.publish(out)

    def on_js(m):
        have["js"].add(m.header.stamp.nanosec)
        maybe(m.header.stamp.nanosec)

    def on_sp(m):
        have["sp"].add(m.header.stamp.nanosec)
        maybe(m.header.stamp.nanosec)

    _sub(node, JointState, "/ring/js", on_js)
    _sub(node, MultiDOFJointTrajectory, "/ring/sp", on_sp)


def _plant(node, ex, a) -> None:
    pub = _pub(node, JointState, "/ring/js")
    pub_gt = _pub(node, WrenchStamped, "/ring/gt")
    gt = WrenchStamped()
    msg = JointState()
    state = {"k": 0, "t0": None}

    def on_cmd(m):
        if m.header.stamp.nanosec != state["k"]:
            return
        state["k"] += 1
        if state["k"] == 200:
            state["t0"] = time.perf_counter()
        msg.header.stamp.nanosec = state["k"]
        pub.publish(msg)
        if a.full:
            gt.header.stamp.nanosec = state["k"]
            pub_gt.publish(gt)

    _sub(node, JointState, "/ring/cmd", on_cmd)
    if BUS is not None:
        BUS.link()
        BUS.attach(ex)
    while pub.get_subscription_count() < 2 or node.count_publishers("/ring/cmd") < 1:
        ex.spin_once(timeout_sec=0.01)
    time.sleep(1.0)
    msg.header.stamp.nanosec = 0
    pub.publish(msg)
    last = time.monotonic()
    while state["k"] < a.samples:
        k0 = state["k"]
        ex.spin_once(timeout_sec=0.1)
        if state["k"] == k0 and time.monotonic() - last > 0.5:  # lost at start: re-send
            msg.header.stamp.nanosec = state["k"]
            pub.publish(msg)
            last = time.monotonic()
        elif state["k"] != k0:
            last = time.monotonic()
    rate = (state["k"] - 200) / (time.perf_counter() - state["t0"])
    print(f"ring rate {rate:.1f}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--role", required=True, help="one role, or several (a,b,c) in one process")
    ap.add_argument("--samples", type=int, default=5000)
    ap.add_argument("--executor", choices=("single", "events"), default="events")
    ap.add_argument("--full", action="store_true", help="plant also publishes /ring/gt")
    ap.add_argument(
        "--intra", action="store_true", help="roles of one process: intra-process delivery"
    )
    a = ap.parse_args()
    roles = a.role.split(",")
    if not set(roles) <= set(ROLES):
        ap.error(f"roles are {ROLES}")
    rclpy.init()
    if a.intra:
        from prr_runtime import intra

        global BUS
        BUS = intra.enable(rclpy.get_default_context())
    ex = SingleThreadedExecutor() if a.executor == "single" else EventsExecutor()
    nodes = [rclpy.create_node(f"ring_{r}") for r in roles]
    for n in nodes:
        ex.add_node(n)
    for r, n in zip(roles, nodes, strict=True):
        if r != "plant":
            globals()[f"_{r}"](n)
    if "plant" in roles:  # the plant drives its process, as in the graph
        _plant(nodes[roles.index("plant")], ex, a)
    else:
        if BUS is not None:
            BUS.link()
            BUS.attach(ex)
        _spin(ex)
    for n in nodes:
        ex.remove_node(n)
        n.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
