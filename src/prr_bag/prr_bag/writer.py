"""Writing a bag as rosbag2 Jazzy does: rosbags' MCAP writer with ``ros_distro: jazzy``, and
the provisional ``metadata.yaml`` of a bag being recorded."""

from __future__ import annotations

from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer

from prr_bag.typestore import ROS_DISTRO, WRITER_VERSION

UNCLOSED = "unclosed"
"""``custom_data.prr_bag`` of the provisional metadata written at open."""
_ROSBAGS_DISTRO = "ros_distro: rosbags"


class BagWriter(Writer):
    """rosbags' Writer (MCAP, metadata version 9) whose metadata, in ``metadata.yaml`` and in
    the MCAP's ``rosbag2`` metadata record, names the distribution that wrote it."""

    def __init__(self, path: str | Path) -> None:
        super().__init__(Path(path), version=WRITER_VERSION, storage_plugin=StoragePlugin.MCAP)

    def close(self) -> None:
        """Close the storage and write ``metadata.yaml``."""
        storage = self.storage
        if storage is not None:
            close_storage = storage.close
            storage.close = lambda version, text: close_storage(version, _distro(text))
        super().close()
        self.metapath.write_text(_distro(self.metapath.read_text("utf8")), "utf8")


def _distro(text: str) -> str:
    return text.replace(_ROSBAGS_DISTRO, f"ros_distro: {ROS_DISTRO}")


def mcap_path(bag: str | Path) -> Path:
    """The MCAP file of a bag directory (the one the metadata names, else the only one)."""
    bag = Path(bag)
    files = sorted(bag.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{bag}: no .mcap file")
    named = bag / f"{bag.name}.mcap"
    return named if named in files else files[0]


def provisional_metadata(path: Path, mcap: str, topics: list[dict]) -> None:
    """Write ``metadata.yaml`` of a bag being recorded: its topics, no counts.

    ``topics``: the ``topic_metadata`` entries (name, type, serialization_format,
    offered_qos_profiles, type_description_hash). rosbags writes the real file at close;
    this one makes a killed recording a recognisable bag (``custom_data.prr_bag:
    unclosed``) that ``prr_bag recover`` completes.
    """
    import yaml

    meta = {
        "rosbag2_bagfile_information": {
            "version": WRITER_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [mcap],
            "duration": {"nanoseconds": 0},
            "starting_time": {"nanoseconds_since_epoch": 0},
            "message_count": 0,
            "topics_with_message_count": [
                {"topic_metadata": t, "message_count": 0} for t in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": mcap,
                    "starting_time": {"nanoseconds_since_epoch": 0},
                    "duration": {"nanoseconds": 0},
                    "message_count": 0,
                }
            ],
            "custom_data": {"prr_bag": UNCLOSED},
            "ros_distro": ROS_DISTRO,
        }
    }
    tmp = path / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(meta, sort_keys=False), encoding="utf-8")
    tmp.replace(path / "metadata.yaml")
