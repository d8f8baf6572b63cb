"""A bare rclpy ring with the graph's topology and no work: the middleware's floor.

Roles (one process each): plant -> (observer -> planner) and (controller); the controller
answers when it has the plant's sample and the planner's set-point of the same stamp,
the plant sends the next sample when it has the command. Same message types as the graph.
With ``--full`` the plant also publishes a ground-truth wrench, and the roles classifier
(estimate -> class -> planner), fts (ground truth, estimate) and recorder (every topic,
raw) make the 7 processes of the whole graph. ``--executor`` picks rclpy's stock
SingleThreadedExecutor or the EventsExecutor the prr nodes use.

    python bench/ring.py --role plant --samples 5000    (and the other roles)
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


def _spin(node, ex) -> None:
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--role",
        choices=("plant", "observer", "planner", "controller", "classifier", "fts", "recorder"),
        required=True,
    )
    ap.add_argument("--samples", type=int, default=5000)
    ap.add_argument("--executor", choices=("single", "events"), default="events")
    ap.add_argument("--full", action="store_true", help="plant also publishes /ring/gt")
    a = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node(f"ring_{a.role}")
    ex = SingleThreadedExecutor() if a.executor == "single" else EventsExecutor()
    ex.add_node(node)
    if a.role == "plant":
        pub = node.create_publisher(JointState, "/ring/js", Q)
        pub_gt = node.create_publisher(WrenchStamped, "/ring/gt", Q)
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

        node.create_subscription(JointState, "/ring/cmd", on_cmd, Q)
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
    elif a.role == "observer":
        pub = node.create_publisher(WrenchStamped, "/ring/est", Q)
        out = WrenchStamped()

        def on_js(m):
            out.header.stamp = m.header.stamp
            pub.publish(out)

        node.create_subscription(JointState, "/ring/js", on_js, Q)
        _spin(node, ex)
    elif a.role == "planner":
        pub = node.create_publisher(MultiDOFJointTrajectory, "/ring/sp", Q)
        out = MultiDOFJointTrajectory()

        def on_est(m):
            out.header.stamp.nanosec = m.header.stamp.nanosec + 1
            pub.publish(out)
            if m.header.stamp.nanosec == 0:
                out.header.stamp.nanosec = 0
                pub.publish(out)

        node.create_subscription(WrenchStamped, "/ring/est", on_est, Q)
        node.create_subscription(WrenchStamped, "/ring/cls", lambda m: None, Q)
        _spin(node, ex)
    elif a.role == "classifier":
        pub = node.create_publisher(WrenchStamped, "/ring/cls", Q)
        out = WrenchStamped()

        def on_est_c(m):
            out.header.stamp = m.header.stamp
            pub.publish(out)

        node.create_subscription(WrenchStamped, "/ring/est", on_est_c, Q)
        _spin(node, ex)
    elif a.role == "fts":
        node.create_subscription(WrenchStamped, "/ring/gt", lambda m: None, Q)
        node.create_subscription(WrenchStamped, "/ring/est", lambda m: None, Q)
        _spin(node, ex)
    elif a.role == "recorder":
        for topic, kind in (
            ("/ring/js", JointState),
            ("/ring/gt", WrenchStamped),
            ("/ring/est", WrenchStamped),
            ("/ring/cls", WrenchStamped),
            ("/ring/sp", MultiDOFJointTrajectory),
            ("/ring/cmd", JointState),
        ):
            node.create_subscription(kind, topic, lambda m: None, Q, raw=True)
        _spin(node, ex)
    else:
        pub = node.create_publisher(JointState, "/ring/cmd", Q)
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

        node.create_subscription(JointState, "/ring/js", on_js, Q)
        node.create_subscription(MultiDOFJointTrajectory, "/ring/sp", on_sp, Q)
        _spin(node, ex)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
