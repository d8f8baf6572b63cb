"""``prr_bag play``: a recorded bag back onto DDS, for inspection beside (not inside) a graph.

Messages go out as recorded (the serialized bytes, their header stamps unchanged) at the
pace of their bag times divided by ``rate``, with the graph's QoS, on another ROS domain
(``domain``) or under other topic names (``prefix``, e.g. ``/replay/prr/joint_states``).
Played into a domain where a prr graph runs, with the graph's own topic names, a bag
would be a second source of joint states, commands and ``/clock``: the player refuses
that unless forced, and the graph's nodes treat a forced replay as a stranger
(:mod:`prr_runtime.sources`).
"""

from __future__ import annotations

import time
from pathlib import Path

LIVE_NODES = ("mujoco_plant", "hardware_bridge", "impedance_controller")
"""Nodes whose presence means a prr graph drives a robot on the domain."""

DISCOVERY = 5.0
"""Wall s the player looks for a live graph before it starts."""


class RefusedError(RuntimeError):
    """Playing here would feed a live graph."""


def live_graph(node, wait: float = DISCOVERY) -> list[str]:
    """The :data:`LIVE_NODES` on the node's domain (waits up to ``wait`` wall s for them)."""
    t0 = time.monotonic()
    while True:
        found = sorted({n for n in node.get_node_names() if n in LIVE_NODES})
        if found or time.monotonic() - t0 > wait:
            return found
        time.sleep(0.05)


def play(
    bag: str | Path,
    domain: int | None = None,
    prefix: str = "",
    rate: float = 1.0,
    force: bool = False,
    topic_names: list[str] | None = None,
    wait: float = DISCOVERY,
) -> int:
    """Publish the bag's messages; returns how many. Raises :class:`RefusedError` (nothing
    published) when a prr graph runs on the target domain under the same topic names.

    Waits up to ``wait`` wall s for a subscriber to match before the first message (the
    topics are volatile: what goes out before a reader matched is not delivered)."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile
    from rosbags.rosbag2 import Reader
    from tqdm import tqdm

    from prr_msgs_py import topics

    if rate <= 0:
        raise ValueError(f"rate {rate} must be > 0")
    if prefix and not prefix.startswith("/"):
        raise ValueError(f"prefix '{prefix}' must start with '/'")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = rclpy.create_node("prr_bag_player", context=ctx)
        live = live_graph(node)
        if live and not prefix and not force:
            raise RefusedError(
                f"a prr graph runs on ROS domain {ctx.get_domain_id()} ({', '.join(live)}): "
                "replay into another domain (--domain) or under --prefix; --force plays into "
                "it anyway, and its nodes then treat the player as a stranger"
            )
        with Reader(bag) as reader:
            wanted = {topics.resolve(t) for t in topic_names or ()}  # graph or recorded names
            conns = [c for c in reader.connections if not wanted or c.topic in wanted]
            pubs = {}
            for c in conns:
                name = topics.graph_name(c.topic) or c.topic  # a graph topic recorded at /
                cls = topics.TOPIC_TYPES.get(name) or _message_class(c.msgtype)
                qos = topics.TOPIC_QOS.get(name, QoSProfile(depth=100))
                pubs[c.id] = node.create_publisher(cls, prefix + c.topic, qos)
            t0 = time.monotonic()
            while time.monotonic() - t0 < wait and not any(
                p.get_subscription_count() for p in pubs.values()
            ):
                time.sleep(0.01)
            total = sum(c.msgcount for c in conns)
            t_bag0 = t_wall0 = None
            n = 0
            for conn, t, raw in tqdm(
                reader.messages(connections=conns), total=total, unit="msg", disable=None
            ):
                if t_bag0 is None:
                    t_bag0, t_wall0 = t, time.monotonic()
                delay = t_wall0 + (t - t_bag0) * 1e-9 / rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                pubs[conn.id].publish(raw)
                n += 1
            for p in pubs.values():  # reliable: what is sent reaches the readers before exit
                p.wait_for_all_acked(Duration(seconds=max(wait, 1.0)))
        return n
    finally:
        rclpy.try_shutdown(context=ctx)


def _message_class(msgtype: str) -> type:
    """The rclpy class of ``pkg/msg/Name``."""
    import importlib

    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
