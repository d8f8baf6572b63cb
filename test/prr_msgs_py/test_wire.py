"""The serialized fast paths give exactly what rclpy serialization and ``convert`` give."""

import math

import numpy as np
import pytest
import rclpy
from helpers import ros
from rclpy.serialization import deserialize_message, serialize_message

from prr_msgs_py import convert, qos, topics, wire
from prr_msgs_py.names import FRAME_FTS, FRAME_PLATFORM_ALIGNED, FRAME_WORLD

rng = np.random.default_rng(7)


def _cases():
    """(layout, encode(stamp, *args), to_msg(stamp, *args), from_msg, arg shapes)."""
    imp = lambda: (int(rng.integers(0, 3)), rng.normal(size=3) * 1e3, rng.random(3))  # noqa: E731
    return {
        "joint_state": (
            wire.JOINT_STATE,
            wire.joint_state_to_raw,
            convert.joint_state_to_msg,
            convert.joint_state_from_msg,
            lambda: [rng.normal(size=6) for _ in range(3)],
        ),
        "torque_command": (
            wire.TORQUE_COMMAND,
            wire.torque_command_to_raw,
            convert.torque_command_to_msg,
            convert.torque_command_from_msg,
            lambda: [rng.normal(size=3)],
        ),
        "pose": (
            wire.POSE,
            wire.pose_to_raw,
            convert.pose_to_msg,
            lambda m: convert.pose_from_msg(m, FRAME_WORLD),
            lambda: [rng.normal(size=3)],
        ),
        "twist": (
            wire.TWIST,
            wire.twist_to_raw,
            convert.twist_to_msg,
            lambda m: convert.twist_from_msg(m, FRAME_WORLD),
            lambda: [rng.normal(size=3)],
        ),
        "wrench": (
            wire.WRENCH,
            wire.wrench_to_raw,
            convert.wrench_to_msg,
            lambda m: convert.wrench_from_msg(m, FRAME_PLATFORM_ALIGNED),
            lambda: [rng.normal(size=3)],
        ),
        "wrench6": (
            wire.WRENCH6,
            wire.wrench6_to_raw,
            convert.wrench6_to_msg,
            lambda m: convert.wrench6_from_msg(m, FRAME_FTS),
            lambda: [rng.normal(size=6)],
        ),
        "setpoint": (
            wire.SETPOINT,
            wire.setpoint_to_raw,
            convert.setpoint_to_msg,
            lambda m: convert.setpoint_from_msg(m, FRAME_WORLD),
            lambda: [rng.normal(size=3) for _ in range(3)] + [imp()],
        ),
        "estimate": (
            wire.ESTIMATE,
            wire.estimate_to_raw,
            convert.estimate_to_msg,
            convert.estimate_from_msg,
            lambda: [rng.normal(size=3) for _ in range(5)] + [rng.normal(size=6)],
        ),
        "classification": (
            wire.CLASSIFICATION,
            wire.classification_to_raw,
            convert.classification_to_msg,
            lambda m: convert.classification_from_msg(m) + convert.distances_from_msg(m),
            lambda: (
                [bool(rng.integers(0, 2)), rng.random(), int(rng.integers(0, 3)), rng.random(3)]
                + [rng.random(3) * 0.3 for _ in range(3)]
            ),
        ),
    }


CASES = _cases()


def _same(a, b) -> bool:
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("name", CASES)
def test_encode_equals_convert_then_rclpy(name):
    layout, encode, to_msg, _, args = CASES[name]
    for _ in range(200):
        stamp = int(rng.integers(0, 2**40))
        a = args()
        data = encode(stamp, *a)
        assert len(data) == layout.size
        assert deserialize_message(data, layout.msg_type) == to_msg(stamp, *a)
        assert layout.view(data) is not None


@pytest.mark.parametrize("name", CASES)
def test_decode_equals_rclpy_then_convert(name):
    layout, _, to_msg, from_msg, args = CASES[name]
    fast = layout.fast
    for _ in range(200):
        msg = to_msg(int(rng.integers(0, 2**40)), *args())
        data = serialize_message(msg)
        assert _same(from_msg(layout.message(data)), from_msg(msg))
    assert layout.fast == fast + 200


@pytest.mark.parametrize("name", CASES)
def test_non_finite_values_fail_with_the_same_error(name):
    layout, _, to_msg, from_msg, args = CASES[name]
    msg = to_msg(5, *args())
    data = bytearray(serialize_message(msg))
    # the first float64 slot: NaN through the fast path, as a real message would carry it
    first = layout._order[0] if isinstance(layout, wire.Variants) else layout
    i = first._start  # the byte offset of the first slot
    data[i : i + 8] = np.float64("nan").tobytes()
    bad = deserialize_message(bytes(data), layout.msg_type)
    with pytest.raises(convert.MessageError) as slow:
        from_msg(bad)
    with pytest.raises(convert.MessageError) as fast:
        from_msg(layout.message(bytes(data)))
    assert str(fast.value) == str(slow.value)


def test_other_layouts_take_the_slow_path_with_convert_results():
    js = convert.joint_state_to_msg(7, np.ones(6), np.zeros(6), np.arange(6.0))
    js.name = list(reversed(js.name))  # a permutation is valid: reordered by name
    slow = wire.JOINT_STATE.slow
    got = convert.joint_state_from_msg(wire.JOINT_STATE.message(serialize_message(js)))
    assert _same(got, convert.joint_state_from_msg(js))
    assert wire.JOINT_STATE.slow == slow + 1
    js.name[0] = "bogus"
    with pytest.raises(convert.MessageError, match=r"^name"):
        convert.joint_state_from_msg(wire.JOINT_STATE.message(serialize_message(js)))
    sp = convert.setpoint_to_msg(
        3, np.ones(3), np.zeros(3), np.zeros(3), (1, np.ones(3), np.ones(3))
    )
    sp.header.frame_id = "map"  # another layout: rclpy decodes it, convert refuses the frame
    slow = wire.SETPOINT.slow
    with pytest.raises(convert.MessageError, match="frame_id"):
        convert.setpoint_from_msg(wire.SETPOINT.message(serialize_message(sp)), FRAME_WORLD)
    assert wire.SETPOINT.slow == slow + 1
    pose = convert.pose_to_msg(3, np.ones(3), frame_id="map")
    with pytest.raises(convert.MessageError, match="frame_id"):
        convert.pose_from_msg(wire.POSE.message(serialize_message(pose)), FRAME_WORLD)


def test_undecodable_bytes_are_a_message_error():
    for data in (b"", b"\x00\x01\x00\x00", bytes(range(256)) * 2):
        with pytest.raises(convert.MessageError, match="serialized message"):
            wire.JOINT_STATE.message(data)


def test_stamp_and_yaw_round_trip():
    data = wire.pose_to_raw(1_234_567_890_123, (0.1, -0.2, -math.pi + 1e-9))
    stamp, x = convert.pose_from_msg(wire.POSE.message(data))
    assert stamp == 1_234_567_890_123
    np.testing.assert_allclose(x, (0.1, -0.2, -math.pi + 1e-9), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="int32"):
        wire.pose_to_raw(2**31 * 10**9, (0.0, 0.0, 0.0))


def test_bytes_through_dds_take_the_fast_path():
    """Fast DDS delivers exactly the layout's bytes: message objects published by any node
    and our serialized ones both read fast, and rosbags (the recorder's reader) reads both."""
    from prr_bag.typestore import typestore

    store = typestore()  # Jazzy's types and prr_msgs'
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node("wire_test", context=ctx)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        spin = lambda: ex.spin_once(timeout_sec=0.01)  # noqa: E731
        for name, (layout, encode, to_msg, from_msg, args) in CASES.items():
            got: list[bytes] = []
            topic = f"/wire_test/{name}"
            node.create_subscription(layout.msg_type, topic, got.append, qos.STATE_QOS, raw=True)
            pub = node.create_publisher(layout.msg_type, topic, qos.STATE_QOS)
            ros.wait_for(lambda p=pub: p.get_subscription_count() > 0, 20.0, spin, "matching")
            a = args()
            pub.publish(to_msg(1, *a))
            pub.publish(encode(2, *a))
            ros.wait_for(lambda g=got: len(g) == 2, 20.0, spin, f"two {name} messages")
            typename = layout.msg_type.__module__.split(".")[0] + "/msg/"
            typename += layout.msg_type.__name__
            for i, data in enumerate(got):
                assert len(data) == layout.size, name
                assert layout.view(data) is not None, name
                assert from_msg(layout.message(data))[0] == i + 1
                store.deserialize_cdr(data, typename)  # a bag of these bytes is readable
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_cdr_walk_ends_where_the_data_ends():
    """The alignment model (padding and end of the data) matches rosbags' CDR serializer,
    which writes no reserved tail, for the layouts and for other shapes."""
    from prr_bag.typestore import typestore
    from prr_msgs_py.wire import _cdr_padding

    store = typestore()
    msgs = [to_msg(5, *args()) for _, _, to_msg, _, args in CASES.values()]
    for names, n in ((["a"], 1), (["ab", "abc"], 0), ([], 0), (["x" * 7] * 3, 3)):
        js = topics.TOPIC_TYPES[topics.JOINT_STATES]()
        js.name = names
        js.position = [1.0] * n
        js.effort = [2.0] * len(names)
        js.header.frame_id = "f" * len(names)
        msgs.append(js)
    for m in msgs:
        name = type(m).__module__.split(".")[0] + "/msg/" + type(m).__name__
        data = serialize_message(m)
        end, gaps = _cdr_padding(m)
        exact = store.serialize_cdr(store.deserialize_cdr(data[:end], name), name)
        assert end == len(exact), name
        assert all(exact[a:b] == bytes(b - a) for a, b in gaps), name  # padding is padding


@pytest.mark.parametrize("name", ["setpoint", "classification", "estimate"])
def test_typed_fast_paths_equal_the_messages_own_serialization(name):
    """Byte for byte, but for the alignment padding, which rclpy leaves uninitialised."""
    _, encode, to_msg, _, args = CASES[name]
    for _ in range(50):
        stamp = int(rng.integers(0, 2**40))
        a = args()
        msg = to_msg(stamp, *a)
        own = wire.serialize(msg)
        data = encode(stamp, *a)
        _, gaps = wire._cdr_padding(msg)
        mask = np.ones(len(own), dtype=bool)
        for lo, hi in gaps:
            mask[lo:hi] = False
        assert len(data) == len(own)
        assert np.array_equal(
            np.frombuffer(data, np.uint8)[mask], np.frombuffer(own, np.uint8)[mask]
        )


def test_setpoint_modes_and_the_message_constants_agree():
    from prr_msgs.msg import ImpedanceSetpoint
    from prr_msgs_py.names import CONTROLLER_MODES, MODE_NORMAL, MODE_REDUCED, MODE_ZERO_G

    assert (ImpedanceSetpoint.MODE_NORMAL, ImpedanceSetpoint.MODE_REDUCED) == (
        MODE_NORMAL,
        MODE_REDUCED,
    )
    assert ImpedanceSetpoint.MODE_ZERO_G == MODE_ZERO_G
    assert sorted(wire.SETPOINT.layouts) == list(CONTROLLER_MODES)
    for mode in CONTROLLER_MODES:
        data = wire.setpoint_to_raw(
            9, np.ones(3), np.zeros(3), np.zeros(3), (mode, np.ones(3), np.ones(3))
        )
        assert deserialize_message(data, ImpedanceSetpoint).mode == mode
        assert convert.setpoint_from_msg(wire.SETPOINT.message(data))[4][0] == mode


def test_read_setpoint_equals_rclpy_then_convert_and_refuses_what_convert_refuses():
    from prr_msgs_py.names import CONTROLLER_MODES

    for _ in range(100):
        mode = int(rng.choice(CONTROLLER_MODES))
        args = (*(rng.normal(size=3) for _ in range(3)), (mode, rng.random(3) * 1e3, rng.random(3)))
        stamp = int(rng.integers(0, 2**40))
        msg = convert.setpoint_to_msg(stamp, *args)
        fast = wire.read_setpoint(serialize_message(msg))
        want = convert.setpoint_from_msg(msg, FRAME_WORLD)
        assert fast[0] == want[0] and fast[4][0] == want[4][0] == mode
        for a, b in zip([*fast[1:4], *fast[4][1:]], [*want[1:4], *want[4][1:]], strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
    data = wire.setpoint_to_raw(
        9, np.ones(3), np.zeros(3), np.zeros(3), (0, np.ones(3), np.ones(3))
    )
    assert wire.read_setpoint(data)[0] == 9
    assert wire.read_setpoint(wire.SETPOINT.message(data)) is None  # not bytes
    msg = deserialize_message(data, wire.SETPOINT.msg_type)
    msg.pose[0] = math.nan
    assert wire.read_setpoint(serialize_message(msg)) is None  # convert says which field
    msg.pose[0], msg.header.frame_id = 0.0, "map"
    assert wire.read_setpoint(serialize_message(msg)) is None  # another frame
    assert wire.read_setpoint(data[:-3]) is None
    fast, slow = wire.SETPOINT.fast, wire.SETPOINT.slow
    msg.header.frame_id, msg.pose[0] = "world", math.nan
    nan = serialize_message(msg)
    assert wire.read_setpoint(nan) is None
    wire.SETPOINT.message(nan)  # the controller's path for it: counted once
    assert (wire.SETPOINT.fast, wire.SETPOINT.slow) == (fast + 1, slow)


def test_encode_refuses_another_number_of_values():
    with pytest.raises(ValueError, match="3 values, got 4"):
        wire.TORQUE_COMMAND.encode(0, [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match="3 values, got 2"):
        wire.TORQUE_COMMAND.encode(0, np.zeros(2))


def test_read_classification_equals_rclpy_then_convert():
    for _ in range(200):
        clamping = bool(rng.integers(0, 2))
        p_chain = rng.random(3)
        chain = int(rng.integers(0, 3)) if clamping else int(np.argmax(p_chain))
        d = [rng.random(3) for _ in range(3)]
        stamp = int(rng.integers(0, 2**40))
        msg = convert.classification_to_msg(stamp, clamping, rng.random(), chain, p_chain, *d)
        data = serialize_message(msg)
        assert wire.read_classification(data) == convert.classification_from_msg(msg)
    assert wire.read_classification(msg) is None  # a message object: convert reads it
    msg.p_clamping = 1.5
    assert wire.read_classification(serialize_message(msg)) is None  # convert says why
    msg.p_clamping = math.nan
    assert wire.read_classification(serialize_message(msg)) is None


def _estimate_msg():
    return convert.estimate_to_msg(
        int(rng.integers(0, 2**40)), *[rng.normal(size=3) for _ in range(5)], rng.normal(size=6)
    )


def test_read_estimate_equals_rclpy_then_convert():
    fast = wire.ESTIMATE.fast
    for _ in range(200):
        msg = _estimate_msg()
        data = serialize_message(msg)
        assert _same(wire.read_estimate(data), convert.estimate_from_msg(msg))
        assert _same(wire.read_estimate(msg), convert.estimate_from_msg(msg))
    assert wire.ESTIMATE.fast == fast + 200


def test_read_estimate_twice_decodes_once_and_gives_arrays_of_its_own():
    data = wire.estimate_to_raw(9, *[rng.normal(size=3) for _ in range(5)], rng.normal(size=6))
    fast = wire.ESTIMATE.fast
    a = wire.read_estimate(data)
    b = wire.read_estimate(data)
    assert wire.ESTIMATE.fast == fast + 1
    assert _same(a, b)
    a.x[0] = 1e9  # a reader that changes its arrays changes no one else's
    assert _same(wire.read_estimate(data).x, b.x)
    c = wire.read_estimate(bytes(bytearray(data)))  # equal bytes, another delivery
    assert wire.ESTIMATE.fast == fast + 2
    assert _same(c, b)


@pytest.mark.parametrize(
    "field, value",
    [
        ("pose.position.z", 0.1),  # not planar
        ("pose.orientation.x", 0.2),  # rotation axis not z
        ("twist.angular.y", 0.3),  # not planar
        ("wrench.force.z", float("inf")),  # ignored, but must be finite
        ("detection_joint_torque", float("nan")),
    ],
)
def test_read_estimate_refuses_with_the_errors_of_convert(field, value):
    msg = _estimate_msg()
    if field == "detection_joint_torque":
        msg.detection_joint_torque[1] = value
    else:
        *path, last = field.split(".")
        obj = msg
        for p in path:
            obj = getattr(obj, p)
        setattr(obj, last, value)
    data = serialize_message(msg)
    assert wire.ESTIMATE.view(data) is not None  # the layout's bytes: the fast path's input
    with pytest.raises(convert.MessageError) as slow:
        convert.estimate_from_msg(msg)
    with pytest.raises(convert.MessageError) as fast:
        wire.read_estimate(data)
    assert str(fast.value) == str(slow.value)
