"""Repair of a bag whose recorder was killed: an MCAP file read record by record as far as it
is complete, rewritten as a complete, indexed bag."""

from __future__ import annotations

import dataclasses
import shutil
import struct
from collections.abc import Iterator
from pathlib import Path

from prr_bag.typestore import typestore
from prr_bag.writer import BagWriter, mcap_path

MCAP_MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x02, 0x03, 0x04, 0x05, 0x06


@dataclasses.dataclass
class McapScan:
    """What a record-by-record read of an MCAP file found (see :func:`scan_mcap`)."""

    path: Path
    size: int = 0
    schemas: dict[int, tuple[str, str, str]] = dataclasses.field(default_factory=dict)
    """schema id -> (type name, encoding, definition)."""
    channels: dict[int, tuple[int, str, str, bytes]] = dataclasses.field(default_factory=dict)
    """channel id -> (schema id, topic, message encoding, metadata map bytes)."""
    counts: dict[int, int] = dataclasses.field(default_factory=dict)
    """channel id -> complete messages."""
    chunks: int = 0
    valid_bytes: int = 0
    """Offset just after the last complete record."""
    closed: bool = False
    """The footer is there: the writer closed the file."""
    stopped: str = ""
    """Why the read stopped before the end of the file ('' if it did not)."""

    @property
    def messages(self) -> int:
        """Complete messages of all channels."""
        return sum(self.counts.values())

    def topic(self, cid: int) -> tuple[str, str]:
        """(topic, message type) of a channel."""
        schema_id, topic, _, _ = self.channels[cid]
        return topic, self.schemas.get(schema_id, ("", "", ""))[0]


def _string(buf: bytes, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, pos)
    return buf[pos + 4 : pos + 4 + n].decode(), pos + 4 + n


def _records(buf: bytes, scan: McapScan) -> Iterator[tuple[int, int, bytes]]:
    """Schemas and channels into ``scan``; yields (channel id, log time, data) of messages."""
    pos, end = 0, len(buf)
    while pos + 9 <= end:
        op, n = buf[pos], struct.unpack_from("<Q", buf, pos + 1)[0]
        body = buf[pos + 9 : pos + 9 + n]
        if len(body) != n:
            raise ValueError(f"record at {pos} cut short")
        pos += 9 + n
        if op == _OP_SCHEMA:
            (sid,) = struct.unpack_from("<H", body)
            name, p = _string(body, 2)
            enc, p = _string(body, p)
            data, _ = _string(body, p)
            scan.schemas[sid] = (name, enc, data)
        elif op == _OP_CHANNEL:
            cid, sid = struct.unpack_from("<HH", body)
            topic, p = _string(body, 4)
            enc, p = _string(body, p)
            (m,) = struct.unpack_from("<I", body, p)
            scan.channels[cid] = (sid, topic, enc, body[p + 4 : p + 4 + m])
        elif op == _OP_MESSAGE:
            cid, _, log_time = struct.unpack_from("<HIQ", body)
            yield cid, log_time, body[22:]


def scan_mcap(path: str | Path, scan: McapScan | None = None) -> Iterator[tuple[int, int, bytes]]:
    """Read an MCAP file record by record, as far as it is complete; yield its messages.

    Yields ``(channel id, log time ns, raw data)`` in file order and fills ``scan`` (schemas,
    channels, counts, where and why it stopped). Tolerates a file cut anywhere, as a killed
    recorder leaves it: it stops at the first record that does not fit into the file or a
    chunk that fails its size or CRC check, and never needs the summary or the footer.
    """
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.storage_mcap import decompress

    scan = scan if scan is not None else McapScan(Path(path))
    scan.path = Path(path)
    with open(path, "rb") as f:
        f.seek(0, 2)
        scan.size = f.tell()
        f.seek(0)
        if f.read(8) != MCAP_MAGIC:
            scan.stopped = "not an MCAP file (bad magic)"
            return
        scan.valid_bytes = 8
        while True:
            head = f.read(9)
            if not head:
                return
            if len(head) < 9:
                scan.stopped = f"record header cut at byte {scan.valid_bytes}"
                return
            op, n = head[0], struct.unpack_from("<Q", head, 1)[0]
            if scan.valid_bytes + 9 + n > scan.size:
                scan.stopped = f"record of {n} bytes at byte {scan.valid_bytes} cut short"
                return
            body = f.read(n)
            if op == _OP_CHUNK:
                try:
                    size, crc = struct.unpack_from("<QI", body, 16)
                    comp, p = _string(body, 28)
                    (m,) = struct.unpack_from("<Q", body, p)
                    inner = decompress(body[p + 8 : p + 8 + m], comp, size, crc)
                    msgs = list(_records(inner, scan))
                except (ReaderError, ValueError, struct.error) as exc:
                    scan.stopped = f"chunk at byte {scan.valid_bytes} unreadable: {exc}"
                    return
                scan.chunks += 1
            elif op == _OP_FOOTER:
                scan.closed = True
                scan.valid_bytes += 9 + n
                if f.read(8) == MCAP_MAGIC:
                    scan.valid_bytes += 8
                return
            else:
                try:
                    msgs = list(_records(head + body, scan))
                except (ValueError, struct.error) as exc:
                    scan.stopped = f"record at byte {scan.valid_bytes} unreadable: {exc}"
                    return
            scan.valid_bytes += 9 + n
            for cid, t, data in msgs:
                scan.counts[cid] = scan.counts.get(cid, 0) + 1
                yield cid, t, data


def _channel_qos(metadata: bytes) -> list:
    """The offered QoS profiles in a channel's metadata map (rosbags' own parser)."""
    from rosbags.rosbag2.metadata import parse_qos

    pos = 0
    while pos < len(metadata):
        key, pos = _string(metadata, pos)
        value, pos = _string(metadata, pos)
        if key == "offered_qos_profiles":
            return parse_qos(value)
    return []


def _metadata_topics(bag: Path) -> list[tuple[str, str, list]]:
    """(topic, type, QoS) of the bag's metadata.yaml, e.g. the provisional one; [] if none."""
    import yaml
    from rosbags.rosbag2.metadata import parse_qos

    try:
        meta = yaml.safe_load((bag / "metadata.yaml").read_text(encoding="utf-8"))
        entries = meta["rosbag2_bagfile_information"]["topics_with_message_count"]
        return [
            (
                t["topic_metadata"]["name"],
                t["topic_metadata"]["type"],
                parse_qos(t["topic_metadata"].get("offered_qos_profiles") or []),
            )
            for t in entries
        ]
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return []


def is_closed(bag: str | Path) -> bool:
    """True if rosbags reads the bag as it is (closed cleanly, or recovered)."""
    from rosbags.rosbag2 import Reader

    try:
        with Reader(bag):
            return True
    except Exception:  # rosbags raises several types for a truncated or absent file
        return False


def recover(bag: str | Path, output: str | Path | None = None) -> McapScan:
    """Rewrite a bag whose recorder was killed as a complete, indexed bag.

    Copies every complete message (in file order, with its log time), the topics with
    their types and QoS (from the MCAP channels, and from the provisional metadata.yaml
    for topics that had no message yet) into a new bag written by rosbags. Without
    ``output`` the bag is repaired in place and the damaged file is kept beside it as
    ``<name>.mcap.damaged``. Returns what the read of the damaged file found.
    """
    bag = Path(bag)
    src = mcap_path(bag)
    final = Path(output) if output is not None else bag
    if output is not None and final.exists():
        raise FileExistsError(f"output '{final}' exists already")
    tmp_root = final.parent / f".{final.name}.recovering"
    if tmp_root.exists():
        shutil.rmtree(tmp_root)
    tmp_root.mkdir(parents=True)
    target = tmp_root / final.name
    from tqdm import tqdm

    store = typestore()
    scan = McapScan(src)
    conns: dict[int, object] = {}
    with (
        BagWriter(target) as w,
        tqdm(desc=f"recover {final.name}", unit="msg", disable=None) as bar,
    ):

        def connection(topic: str, msgtype: str, qos: list):
            return w.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos)

        for cid, t, data in scan_mcap(src, scan):
            if cid not in conns:
                topic, msgtype = scan.topic(cid)
                conns[cid] = connection(topic, msgtype, _channel_qos(scan.channels[cid][3]))
            w.write(conns[cid], t, data)
            bar.update()
        seen = {scan.topic(cid)[0] for cid in conns}
        for topic, msgtype, qos in _metadata_topics(bag):
            if topic not in seen:
                connection(topic, msgtype, qos)
    if output is None:
        src.rename(src.with_name(src.name + ".damaged"))
        for f in target.iterdir():
            f.replace(bag / f.name)
    else:
        target.rename(final)
    shutil.rmtree(tmp_root)
    return scan
