"""``prr_bag``: record, inspect and plot the graph's topics as rosbag2 (MCAP) bags.

    prr_bag record [-o DIR] [TOPIC ...]    record (all graph topics by default) until SIGINT/SIGTERM
    prr_bag info BAG                       topics, types, counts, rates, duration
    prr_bag plot BAG [-o PNG]              contact force, F^_ext, pose and mode over time

Recording uses rosbags with the MCAP storage plugin and writes the raw bytes each
subscription received (no re-serialisation), with every topic's QoS in the metadata, so
``ros2 bag info``/``play`` on Jazzy read the bag. Timestamps are the recorder's clock at
reception (simulated time with use_sim_time); messages carry their sample in the header.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

WRITER_VERSION = 9  # rosbag2 metadata version of Jazzy


def msgtype_name(cls) -> str:
    """``pkg/msg/Name`` of a generated rclpy message class."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def rosbags_qos(profile):
    """A rosbags Qos from an rclpy QoSProfile (for the bag's metadata)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def dur(d):
        ns = d.nanoseconds
        return QosTime(0x7FFFFFFF, 0xFFFFFFFF) if ns == 0 else QosTime(ns // 10**9, ns % 10**9)

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=dur(profile.deadline),
        lifespan=dur(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=dur(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


# ---------------------------------------------------------------------------- record
def make_recorder(output: Path, topic_names: list[str] | None, wait: float):
    """The recorder node class, bound to its output and topics."""
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from prr_msgs_py import topics
    from prr_msgs_py.node_tools import FaultCounter

    class Recorder(Node):
        """Writes every message of the chosen topics, as received, into one bag."""

        def __init__(self, **kwargs):
            super().__init__("prr_bag_recorder", **kwargs)
            names = topic_names or list(topics.TOPIC_TYPES)
            unknown = [t for t in names if t not in topics.TOPIC_TYPES]
            if unknown:
                raise SystemExit(
                    f"prr_bag: unknown topics {unknown}; known: {sorted(topics.TOPIC_TYPES)}"
                )
            self.writer = Writer(output, version=WRITER_VERSION, storage_plugin=StoragePlugin.MCAP)
            self.writer.open()
            self.faults = FaultCounter(self.get_logger())
            store = get_typestore(Stores.ROS2_JAZZY)
            self.counts: dict[str, int] = {}
            self.conns = {}
            for name in names:
                cls, q = topics.TOPIC_TYPES[name], topics.TOPIC_QOS[name]
                self.conns[name] = self.writer.add_connection(
                    name, msgtype_name(cls), typestore=store, offered_qos_profiles=[rosbags_qos(q)]
                )
                self.counts[name] = 0
            # Subscribe to the plant's joint states last, once the others have publishers:
            # a plant waiting for its subscribers then knows the recorder is ready.
            order = [n for n in names if n != topics.JOINT_STATES] + (
                [topics.JOINT_STATES] if topics.JOINT_STATES in names else []
            )
            self.pending = list(order)
            self.t0 = time.monotonic()
            self.wait = wait
            self._subscribe_ready()
            if self.pending:  # steady clock: /clock only starts once we are subscribed
                self.create_timer(
                    0.02, self._subscribe_ready, clock=Clock(clock_type=ClockType.STEADY_TIME)
                )
            self.get_logger().info(f"recording {len(names)} topics to {output}")

        def _subscribe_ready(self) -> None:
            late = time.monotonic() - self.t0 > self.wait
            while self.pending:
                name = self.pending[0]
                others_ready = (
                    name != topics.JOINT_STATES
                    or late
                    or all(self.count_publishers(n) > 0 for n in self.conns if n != name)
                )
                if not others_ready:
                    return
                q = topics.TOPIC_QOS[name]
                deep = QoSProfile(
                    history=HistoryPolicy.KEEP_LAST,
                    depth=1000,
                    reliability=q.reliability,
                    durability=q.durability,
                )
                self.create_subscription(
                    topics.TOPIC_TYPES[name],
                    name,
                    lambda data, name=name: self._write(name, data),
                    deep,
                    raw=True,
                )
                self.pending.pop(0)

        def _write(self, name: str, data: bytes) -> None:
            self.writer.write(self.conns[name], self.get_clock().now().nanoseconds, data)
            self.counts[name] += 1

        def close(self) -> None:
            """Finish the bag (metadata and MCAP summary)."""
            self.writer.close()
            total = sum(self.counts.values())
            print(f"prr_bag: {total} messages in {output}", flush=True)

    return Recorder


def record(args) -> int:
    """``prr_bag record``."""
    from prr_msgs_py.node_tools import run_node

    out = Path(args.output or f"bags/run_{time.strftime('%Y%m%d_%H%M%S')}")
    cls = make_recorder(out, args.topics or None, args.wait)
    return run_node(cls, args=[sys.argv[0], *args.ros_args])


# ---------------------------------------------------------------------------- read
def read_bag(path: str | Path, names: list[str] | None = None) -> dict[str, list]:
    """Deserialised messages per topic: {topic: [(bag time ns, msg), ...]}."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list] = {}
    with Reader(path) as reader:
        conns = [c for c in reader.connections if names is None or c.topic in names]
        for conn, t, raw in reader.messages(connections=conns):
            out.setdefault(conn.topic, []).append((t, store.deserialize_cdr(raw, conn.msgtype)))
    return out


def info(args) -> int:
    """``prr_bag info``."""
    import yaml
    from rosbags.rosbag2 import Reader

    with Reader(args.bag) as reader:
        dur = reader.duration * 1e-9
        print(f"bag:      {args.bag}")
        meta = yaml.safe_load((Path(args.bag) / "metadata.yaml").read_text())[
            "rosbag2_bagfile_information"
        ]
        print(f"storage:  {meta['storage_identifier']}, rosbag2 version {meta['version']}")
        print(f"duration: {dur:.3f} s, {reader.message_count} messages")
        print(f"{'topic':44s} {'type':42s} {'count':>7s} {'rate Hz':>8s}")
        for c in sorted(reader.connections, key=lambda c: c.topic):
            rate = c.msgcount / dur if dur > 0 else 0.0
            print(f"{c.topic:44s} {c.msgtype:42s} {c.msgcount:7d} {rate:8.1f}")
    return 0


def series(path: str | Path) -> dict:
    """The plotted signals of a bag, as arrays over the header stamps (s)."""
    from prr_msgs_py import topics

    msgs = read_bag(
        path,
        [
            topics.GT_CONTACT_WRENCH,
            topics.EST_EXTERNAL_WRENCH,
            topics.EST_PLATFORM_POSE,
            topics.GT_PLATFORM_POSE,
            topics.DESIRED_TRAJECTORY,
            topics.PLANNER_EVENTS,
        ],
    )

    def stamp(m):
        return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

    out = {}
    w = msgs.get(topics.GT_CONTACT_WRENCH, [])
    out["t_f"] = np.array([stamp(m) for _, m in w])
    out["f"] = np.array([np.hypot(m.wrench.force.x, m.wrench.force.y) for _, m in w])
    e = msgs.get(topics.EST_EXTERNAL_WRENCH, [])
    out["t_F"] = np.array([stamp(m) for _, m in e])
    out["F"] = np.array(
        [[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for _, m in e]
    ).reshape(-1, 3)
    for key, topic in (("x_est", topics.EST_PLATFORM_POSE), ("x_true", topics.GT_PLATFORM_POSE)):
        p = msgs.get(topic, [])
        out["t_" + key] = np.array([stamp(m) for _, m in p])
        out[key] = np.array(
            [
                [
                    m.pose.position.x,
                    m.pose.position.y,
                    2 * np.arctan2(m.pose.orientation.z, m.pose.orientation.w),
                ]
                for _, m in p
            ]
        ).reshape(-1, 3)
    d = msgs.get(topics.DESIRED_TRAJECTORY, [])
    out["t_mode"] = np.array([stamp(m) for _, m in d])
    out["mode"] = np.array(
        [m.points[0].velocities[1].angular.z if len(m.joint_names) > 1 else 0.0 for _, m in d]
    )
    out["events"] = [
        (stamp(m), {kv.key: kv.value for kv in m.status[0].values}.get("kind", ""))
        for _, m in msgs.get(topics.PLANNER_EVENTS, [])
    ]
    return out


def plot(args) -> int:
    """``prr_bag plot``: contact force, F^_ext, pose and mode with the contact markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .fts import evaluate

    s = series(args.bag)
    contacts = evaluate(s["t_f"], s["f"], s["events"]) if len(s["t_f"]) else []
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True, dpi=110)
    ax[0].plot(s["t_f"], s["f"], "k", label="contact force f_C (sensor)")
    ax[0].set_ylabel("N")
    for i, lab in enumerate(("F^_x (N)", "F^_y (N)", "M^_z (N m)")):
        ax[1].plot(s["t_F"], s["F"][:, i] if len(s["F"]) else [], label=lab)
    ax[1].set_ylabel("F^_ext")
    for i, lab in enumerate(("x", "y")):
        ax[2].plot(
            s["t_x_true"], s["x_true"][:, i] if len(s["x_true"]) else [], label=f"{lab} true"
        )
        ax[2].plot(
            s["t_x_est"],
            s["x_est"][:, i] if len(s["x_est"]) else [],
            "--",
            label=f"{lab} estimated",
        )
    ax[2].set_ylabel("m")
    ax[3].step(s["t_mode"], s["mode"], where="post", label="mode (0 normal, 1 reduced, 2 zero-g)")
    ax[3].set_ylabel("mode")
    ax[3].set_xlabel("simulated time (s)")
    for c in contacts:
        for a in ax:
            if c.detection is not None:
                a.axvline(c.detection, color="b", lw=0.8)
            if c.end is not None:
                a.axvline(c.end, color="g", lw=0.8)
        ax[0].plot([c.peak_time], [c.peak_force], "rv")
    for a in ax:
        a.legend(loc="upper left", fontsize=7)
        a.grid(alpha=0.3)
    title = "blue: detection, green: contact end"
    if contacts:
        c = contacts[0]
        title += f"; peak {c.peak_force:.1f} N"
        if c.duration is not None:
            title += f", contact {c.duration * 1e3:.0f} ms"
    ax[0].set_title(title)
    fig.tight_layout()
    out = Path(args.output or Path(args.bag) / "plot.png")
    fig.savefig(out)
    print(f"wrote {out}")
    return 0


def main(argv=None) -> int:
    """Entry point of ``prr_bag`` (``ros2 run prr_sim prr_bag``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    ap = argparse.ArgumentParser(
        prog="prr_bag", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="record topics into a new bag")
    r.add_argument("-o", "--output", help="bag directory (must not exist)")
    r.add_argument(
        "--wait", type=float, default=10.0, help="s to wait for publishers before joint states"
    )
    r.add_argument("topics", nargs="*", help="topics (default: all graph topics)")
    i = sub.add_parser("info", help="summary of a bag")
    i.add_argument("bag")
    p = sub.add_parser("plot", help="plot a bag to PNG")
    p.add_argument("bag")
    p.add_argument("-o", "--output")
    a = ap.parse_args(argv)
    a.ros_args = ros_args
    return {"record": record, "info": info, "plot": plot}[a.cmd](a)


if __name__ == "__main__":
    raise SystemExit(main())


def write_loop_bag(path, t, f, F, x_est, mode, events) -> Path:
    """A bag of an in-process run: contact force, F^_ext, estimated pose, mode, events.

    Same topics and types as the graph's, serialised with rosbags' Jazzy typestore and
    stamped with the simulated time of each sample.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from prr_msgs_py import topics

    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vec, Wrench, WS = (
        T["geometry_msgs/msg/Vector3"],
        T["geometry_msgs/msg/Wrench"],
        T["geometry_msgs/msg/WrenchStamped"],
    )
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    Pose, PS = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseStamped"]
    DA, DS, KV = (
        T[f"diagnostic_msgs/msg/{n}"] for n in ("DiagnosticArray", "DiagnosticStatus", "KeyValue")
    )
    path = Path(path)
    with Writer(path, version=WRITER_VERSION, storage_plugin=StoragePlugin.MCAP) as w:

        def conn(name):
            cls, q = topics.TOPIC_TYPES[name], topics.TOPIC_QOS[name]
            return w.add_connection(
                name, msgtype_name(cls), typestore=store, offered_qos_profiles=[rosbags_qos(q)]
            )

        c_f, c_F, c_x, c_ev = (
            conn(n)
            for n in (
                topics.GT_CONTACT_WRENCH,
                topics.EST_EXTERNAL_WRENCH,
                topics.EST_PLATFORM_POSE,
                topics.PLANNER_EVENTS,
            )
        )
        c_mode = w.add_connection(
            "/prr/evaluation/controller_mode", "std_msgs/msg/Int32", typestore=store
        )
        Int32 = T["std_msgs/msg/Int32"]
        for i in range(len(t)):
            ns = round(float(t[i]) * 1e9)
            h = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="fts")
            w.write(
                c_f,
                ns,
                store.serialize_cdr(
                    WS(
                        header=h,
                        wrench=Wrench(
                            force=Vec(x=float(f[i]), y=0.0, z=0.0), torque=Vec(x=0.0, y=0.0, z=0.0)
                        ),
                    ),
                    WS.__msgtype__,
                ),
            )
            h2 = Header(stamp=h.stamp, frame_id="platform_aligned")
            w.write(
                c_F,
                ns,
                store.serialize_cdr(
                    WS(
                        header=h2,
                        wrench=Wrench(
                            force=Vec(x=float(F[i, 0]), y=float(F[i, 1]), z=0.0),
                            torque=Vec(x=0.0, y=0.0, z=float(F[i, 2])),
                        ),
                    ),
                    WS.__msgtype__,
                ),
            )
            yaw = float(x_est[i, 2])
            pose = Pose(
                position=Point(x=float(x_est[i, 0]), y=float(x_est[i, 1]), z=0.0),
                orientation=Quat(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
            )
            w.write(
                c_x,
                ns,
                store.serialize_cdr(
                    PS(header=Header(stamp=h.stamp, frame_id="world"), pose=pose), PS.__msgtype__
                ),
            )
            w.write(c_mode, ns, store.serialize_cdr(Int32(data=int(mode[i])), Int32.__msgtype__))
        for te, kind in events:
            ns = round(te * 1e9)
            st = DS(
                level=0,
                name="prr/planner_event",
                message=kind,
                hardware_id="",
                values=[KV(key="kind", value=kind), KV(key="detail", value="")],
            )
            msg = DA(
                header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=""),
                status=[st],
            )
            w.write(c_ev, ns, store.serialize_cdr(msg, DA.__msgtype__))
    return path
