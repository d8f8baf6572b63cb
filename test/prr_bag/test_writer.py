"""The bag writer names Jazzy in both copies of the metadata; the provisional metadata of
a bag being recorded is a rosbag2 metadata file that lists its topics."""

from __future__ import annotations

import yaml

from prr_bag.typestore import typestore
from prr_bag.writer import UNCLOSED, BagWriter, mcap_path, provisional_metadata


def test_closed_bag_says_jazzy_in_the_yaml_and_in_the_mcap(tmp_path):
    store = typestore()
    with BagWriter(tmp_path / "b") as w:
        c = w.add_connection("/x", "std_msgs/msg/Int32", typestore=store)
        w.write(c, 5, store.serialize_cdr(store.types["std_msgs/msg/Int32"](data=3), c.msgtype))
    meta = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["ros_distro"] == "jazzy"
    assert meta["rosbag2_bagfile_information"]["version"] == 9
    data = mcap_path(tmp_path / "b").read_bytes()
    assert b"ros_distro: jazzy" in data and b"ros_distro: rosbags" not in data


def test_provisional_metadata_lists_the_topics_and_says_unclosed(tmp_path):
    entry = {"name": "/x", "type": "std_msgs/msg/Int32", "offered_qos_profiles": []}
    provisional_metadata(tmp_path, "b.mcap", [entry])
    info = yaml.safe_load((tmp_path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"] == {"prr_bag": UNCLOSED} and info["ros_distro"] == "jazzy"
    assert info["topics_with_message_count"] == [{"topic_metadata": entry, "message_count": 0}]
    assert info["relative_file_paths"] == ["b.mcap"]
