"""Who holds a DDS participant on this test session's domain.

Fast DDS gives each participant the first free participant id, and binds its metatraffic
unicast port ``7400 + 250 * domain + 10 + 2 * id`` (RTPS well-known ports). With
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, rmw_fastrtps pings only the first 32 ids on
127.0.0.1: once 32 participants live on the domain, the next ones find nobody. A process a
test forgot, or a context it did not shut down, therefore breaks every later graph test.
"""

from __future__ import annotations

import os
from pathlib import Path

PORT_BASE, DOMAIN_GAIN, UNICAST_OFFSET, PARTICIPANT_GAIN = 7400, 250, 10, 2
MAX_IDS = 120
EPHEMERAL = 32768
"""Linux's first ephemeral port: above it any socket may sit, so no port there is read as a
participant's."""


def metatraffic_ports(domain: int) -> dict[int, int]:
    """{metatraffic unicast port: participant id} of ``domain`` (below :data:`EPHEMERAL`)."""
    base = PORT_BASE + DOMAIN_GAIN * domain + UNICAST_OFFSET
    ports = (base + PARTICIPANT_GAIN * i for i in range(MAX_IDS))
    return {port: i for i, port in enumerate(ports) if port < EPHEMERAL}


def _bound_inodes(ports: dict[int, int]) -> dict[int, int]:
    """{socket inode: participant id} of the UDP sockets bound to one of ``ports``."""
    found = {}
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            cols = line.split()
            port = int(cols[1].rsplit(":", 1)[1], 16)
            if port in ports:
                found[int(cols[9])] = ports[port]
    return found


def in_use(domain: int) -> bool:
    """Whether any process on this host binds a discovery port of ``domain`` (its
    metatraffic multicast port, used outside LOCALHOST, or a participant's unicast one)."""
    ports = metatraffic_ports(domain)
    ports[PORT_BASE + DOMAIN_GAIN * domain] = -1
    return bool(_bound_inodes(ports))


def participants(domain: int) -> dict[int, list[int]]:
    """{pid: participant ids} of every process holding a participant on ``domain``."""
    inodes = _bound_inodes(metatraffic_ports(domain))
    held: dict[int, list[int]] = {}
    if not inodes:
        return held
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if link.startswith("socket:["):
                ident = inodes.get(int(link[8:-1]))
                if ident is not None:
                    held.setdefault(int(pid), []).append(ident)
    return held


def has_env(pid: int, name: str, value: str) -> bool:
    """Whether process ``pid`` was started with ``name=value`` in its environment."""
    try:
        raw = Path(f"/proc/{pid}/environ").read_bytes()
    except OSError:
        return False
    return f"{name}={value}".encode() in raw.split(b"\0")


def command(pid: int) -> str:
    """The command line of ``pid`` (empty if it is gone)."""
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return ""
    return raw.replace(b"\0", b" ").decode(errors="replace").strip()
