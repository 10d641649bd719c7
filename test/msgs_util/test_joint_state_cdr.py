"""sensor_msgs/JointState CDR without Python messages (ptc_msgs_util.cdr).

The references are two independent serialisers: rclpy's (rmw's type support: the bytes the
loop really exchanges; it leaves garbage in padding bytes and may append bytes after the
message) and rosbags' typestore for Jazzy (zero padding, nothing appended).  The encoder must
equal rosbags byte for byte and rclpy on every byte that is not padding; the reader must
decode rclpy's bytes, garbage included, and refuse malformed input with JointStateCdrError
only.
"""

from __future__ import annotations

import struct
import subprocess
import sys

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import Nodetype as RosbagsNodetype
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import (
    JOINT_STATE_FIELDDEFS,
    JOINT_TRAJECTORY_FIELDDEFS,
    NANOSECONDS,
    JointStateCdrError,
    JointStateReader,
    JointStateWriter,
    Nodetype,
    SampleBatchWriter,
    batch_point_stamps,
    encode_joint_state,
)

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_RB_JOINT_STATE = TYPESTORE.types["sensor_msgs/msg/JointState"]
_RB_HEADER = TYPESTORE.types["std_msgs/msg/Header"]
_RB_TIME = TYPESTORE.types["builtin_interfaces/msg/Time"]

ALPHABET = list("abcxyz_019") + ["é", "ß", "日本", "🤖", " ", "\u00a0"]
BAXTER_NAMES = ["head_nod", "head_pan", "left_e0", "left_e1", "left_s0", "left_s1", "left_w0",
                "left_w1", "left_w2", "right_e0", "right_e1", "right_s0", "right_s1",
                "right_w0", "right_w1", "right_w2", "torso_t0"]


# --- helpers ----------------------------------------------------------------------------------
def random_name(rng: np.random.Generator) -> str:
    # lengths 0..13 in characters, so every alignment of the next field occurs
    return "".join(rng.choice(ALPHABET) for _ in range(int(rng.integers(0, 14))))


def random_case(rng: np.random.Generator) -> dict:
    names = [random_name(rng) for _ in range(int(rng.integers(0, 9)))]
    sizes = rng.integers(0, 10, 3)
    sec = int(rng.integers(-2**31, 2**31))
    nanosec = int(rng.integers(0, NANOSECONDS))
    return {
        "stamp_ns": sec * NANOSECONDS + nanosec,
        "sec": sec,
        "nanosec": nanosec,
        "names": names,
        "position": rng.normal(0.0, 3.0, sizes[0]),
        "velocity": rng.normal(0.0, 3.0, sizes[1]),
        "effort": rng.normal(0.0, 3.0, sizes[2]),
        "frame_id": random_name(rng) if rng.random() < 0.6 else "",
    }


def cases(seed: int, count: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    fixed = [
        {"names": [], "position": [], "velocity": [], "effort": [], "frame_id": ""},
        {"names": [""], "position": [], "velocity": [], "effort": [], "frame_id": ""},
        {"names": ["", "", ""], "position": [1.0], "velocity": [], "effort": [2.0, 3.0],
         "frame_id": "base"},
        {"names": BAXTER_NAMES, "position": np.linspace(-1, 1, 17),
         "velocity": np.linspace(2, 3, 17), "effort": np.linspace(-50, 50, 17),
         "frame_id": ""},
        {"names": ["日本語", "🤖"], "position": [np.pi, -np.e], "velocity": [np.inf, -0.0],
         "effort": [1e-300], "frame_id": "ünïcode"},
    ]
    for k, case in enumerate(fixed):
        case.update(sec=k * 1000 - 2, nanosec=999_999_999 - k)
        case["stamp_ns"] = case["sec"] * NANOSECONDS + case["nanosec"]
        for key in ("position", "velocity", "effort"):
            case[key] = np.asarray(case[key], dtype=float)
    return fixed + [random_case(rng) for _ in range(count)]


def ros_message(case: dict) -> JointState:
    message = JointState()
    message.header.stamp.sec = case["sec"]
    message.header.stamp.nanosec = case["nanosec"]
    message.header.frame_id = case["frame_id"]
    message.name = list(case["names"])
    message.position = case["position"].tolist()
    message.velocity = case["velocity"].tolist()
    message.effort = case["effort"].tolist()
    return message


def rosbags_bytes(case: dict) -> bytes:
    message = _RB_JOINT_STATE(
        header=_RB_HEADER(stamp=_RB_TIME(sec=case["sec"], nanosec=case["nanosec"]),
                          frame_id=case["frame_id"]),
        name=list(case["names"]),
        position=np.asarray(case["position"], dtype=np.float64),
        velocity=np.asarray(case["velocity"], dtype=np.float64),
        effort=np.asarray(case["effort"], dtype=np.float64))
    return bytes(TYPESTORE.serialize_cdr(message, "sensor_msgs/msg/JointState"))


def encode(case: dict) -> bytes:
    return encode_joint_state(case["stamp_ns"], case["names"], case["position"],
                              case["velocity"], case["effort"], case["frame_id"])


def assert_decoded(decoded, case: dict) -> None:
    assert decoded.stamp_ns == case["stamp_ns"]
    assert decoded.names == tuple(case["names"])
    for key in ("position", "velocity", "effort"):
        np.testing.assert_array_equal(getattr(decoded, key), case[key])
        assert getattr(decoded, key).dtype == np.float64


def assert_same_message(message: JointState, case: dict) -> None:
    assert message.header.stamp.sec == case["sec"]
    assert message.header.stamp.nanosec == case["nanosec"]
    assert message.header.frame_id == case["frame_id"]
    assert list(message.name) == list(case["names"])
    for key in ("position", "velocity", "effort"):
        np.testing.assert_array_equal(np.asarray(getattr(message, key), dtype=float), case[key])


CASES = cases(20261213, 150)


# --- the definition ----------------------------------------------------------------------------
def test_the_joint_state_definition_is_rosbags_jazzy():
    assert {kind.name: int(kind) for kind in Nodetype} == \
        {kind.name: int(kind) for kind in RosbagsNodetype}
    for msgtype, definition in JOINT_STATE_FIELDDEFS.items():
        assert definition == TYPESTORE.fielddefs[msgtype], msgtype


def test_the_joint_trajectory_definition_is_rosbags_jazzy():
    for msgtype, definition in JOINT_TRAJECTORY_FIELDDEFS.items():
        assert definition == TYPESTORE.fielddefs[msgtype], msgtype


def test_the_codec_imports_no_rosbags():
    """The nodes' hot path module loads without rosbags (or ROS)."""
    code = ("import sys, ptc_msgs_util.cdr; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'rosbags', 'rclpy'}))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "[]"


# --- encoding ------------------------------------------------------------------------------------
def test_encoding_equals_rosbags_byte_for_byte():
    for case in CASES:
        assert encode(case) == rosbags_bytes(case), case


def test_encoding_equals_rclpy_except_in_padding():
    """Where rclpy's bytes differ, both zero-padding serialisers leave zeros.

    rclpy's extra bytes (if any) come after the end of the message.
    """
    for case in CASES:
        ours, reference = encode(case), serialize_message(ros_message(case))
        zero_padded = rosbags_bytes(case)
        assert len(reference) >= len(ours)
        differing = [i for i in range(len(ours)) if ours[i] != reference[i]]
        assert all(ours[i] == 0 and zero_padded[i] == 0 for i in differing), case
        # padding is at most 3 bytes before a 4-aligned field or 7 before doubles
        assert len(differing) <= 3 * (2 + len(case["names"])) + 7 * 3


def test_rclpy_reads_what_we_encode():
    for case in CASES:
        assert_same_message(deserialize_message(encode(case), JointState), case)


def test_encoding_negative_and_large_stamps():
    for stamp_ns in (-1, -NANOSECONDS, -NANOSECONDS - 1, 0, 1, (2**31 - 1) * NANOSECONDS + 1):
        sec, nanosec = divmod(stamp_ns, NANOSECONDS)
        assert 0 <= nanosec < NANOSECONDS
        data = encode_joint_state(stamp_ns, ["a"], [1.0])
        assert struct.unpack_from("<iI", data, 4) == (sec, nanosec)
        message = deserialize_message(data, JointState)
        assert (message.header.stamp.sec, message.header.stamp.nanosec) == (sec, nanosec)
        assert JointStateReader().read(data).stamp_ns == stamp_ns


def test_writer_equals_the_encoder_and_rosbags():
    rng = np.random.default_rng(7)
    for case in CASES:
        sizes = [len(case[key]) for key in ("position", "velocity", "effort")]
        if case["frame_id"]:
            continue  # the writer has no frame_id
        writer = JointStateWriter(case["names"], *sizes)
        for _ in range(3):  # the template is reused: every write is complete on its own
            arrays = [rng.normal(0.0, 10.0, n) for n in sizes]
            stamp_ns = int(rng.integers(-2**31 * NANOSECONDS, 2**31 * NANOSECONDS))
            data = writer.write(stamp_ns, *[a if a.size else None for a in arrays])
            expected = encode_joint_state(stamp_ns, case["names"], *arrays)
            assert data == expected
            sec, nanosec = divmod(stamp_ns, NANOSECONDS)
            assert data == rosbags_bytes({"sec": sec, "nanosec": nanosec, "frame_id": "",
                                          "names": case["names"], "position": arrays[0],
                                          "velocity": arrays[1], "effort": arrays[2]})


def test_writer_output_is_a_snapshot():
    writer = JointStateWriter(["a", "b"], effort_size=2)
    first = writer.write(1, effort=np.array([1.0, 2.0]))
    second = writer.write(2, effort=np.array([3.0, 4.0]))
    reader = JointStateReader()
    np.testing.assert_array_equal(reader.read(first).effort, [1.0, 2.0])
    assert reader.read(first).stamp_ns == 1
    np.testing.assert_array_equal(reader.read(second).effort, [3.0, 4.0])
    assert isinstance(first, bytes)


def test_writer_is_the_controller_command_layout():
    """The controller's command: 7 right-arm names, effort only; rclpy reads it back."""
    names = ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2"]
    effort = np.array([1.5, -25.0, 0.1, -14.0, 0.2, 0.1, 0.0])
    message = deserialize_message(JointStateWriter(names, effort_size=7).write(
        12 * NANOSECONDS + 345, effort=effort), JointState)
    assert list(message.name) == names
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (12, 345)
    assert len(message.position) == len(message.velocity) == 0
    np.testing.assert_array_equal(message.effort, effort)


# --- reading --------------------------------------------------------------------------------------
def test_reader_decodes_rclpy_bytes_with_garbage_padding():
    reader = JointStateReader()
    garbage_seen = False
    for case in CASES:
        data = serialize_message(ros_message(case))
        garbage_seen |= data[:len(encode(case))] != encode(case) or len(data) > len(encode(case))
        assert_decoded(reader.read(data), case)  # the warm reader
        assert_decoded(JointStateReader().read(data), case)  # a fresh one
    assert garbage_seen  # the test exercises non-zero padding / trailing bytes


def test_reader_decodes_rosbags_and_our_bytes():
    reader = JointStateReader()
    for case in CASES:
        assert_decoded(reader.read(rosbags_bytes(case)), case)
        assert_decoded(reader.read(encode(case)), case)


def test_decoded_arrays_are_read_only():
    decoded = JointStateReader().read(encode_joint_state(5, ["a"], [1.0], [2.0], [3.0]))
    for array in (decoded.position, decoded.velocity, decoded.effort):
        assert not array.flags.writeable


def test_reader_follows_a_change_of_names():
    reader = JointStateReader()
    a = {"names": ["right_s0", "right_s1"], "position": np.array([1.0, 2.0])}
    b = {"names": ["right_s1", "right_s0"], "position": np.array([3.0, 4.0])}  # same sizes
    c = {"names": ["right_s0", "right_s1", "right_e0"], "position": np.array([5.0, 6.0, 7.0])}
    d = {"names": ["right_s0", "right_s1x"], "position": np.array([8.0, 9.0])}  # longer name
    for k, case in enumerate([a, b, a, c, d, a, c]):
        data = encode_joint_state(k, case["names"], case["position"])
        decoded = reader.read(data)
        assert decoded.names == tuple(case["names"])
        np.testing.assert_array_equal(decoded.position, case["position"])
        assert decoded.stamp_ns == k


def test_reader_follows_a_change_of_frame_id():
    reader = JointStateReader()
    for k, frame in enumerate(["", "a", "base_link", "", "日本"]):
        decoded = reader.read(encode_joint_state(k, ["j1", "j2"], [1.0 + k, 2.0], frame_id=frame))
        assert decoded.names == ("j1", "j2")
        np.testing.assert_array_equal(decoded.position, [1.0 + k, 2.0])


def test_reader_follows_a_change_of_array_lengths_with_the_same_names():
    reader = JointStateReader()
    names = ["right_s0", "right_s1", "right_e0"]
    sizes = [(3, 3, 3), (3, 3, 0), (0, 0, 3), (3, 0, 3), (2, 5, 1), (3, 3, 3), (0, 0, 0),
             (1, 0, 0), (0, 1, 0), (0, 0, 1), (3, 3, 3)]
    rng = np.random.default_rng(3)
    for k, (p, v, e) in enumerate(sizes):
        arrays = [rng.normal(size=n) for n in (p, v, e)]
        decoded = reader.read(serialize_message(ros_message({
            "sec": k, "nanosec": 1, "frame_id": "", "names": names, "position": arrays[0],
            "velocity": arrays[1], "effort": arrays[2]})))
        assert decoded.names == tuple(names)
        assert decoded.stamp_ns == k * NANOSECONDS + 1
        for got, want in zip((decoded.position, decoded.velocity, decoded.effort), arrays,
                             strict=True):
            np.testing.assert_array_equal(got, want)


def test_reader_on_a_mixed_stream_equals_a_fresh_reader_each_time():
    reader = JointStateReader()
    rng = np.random.default_rng(11)
    pool = CASES[:40]
    for index in rng.integers(0, len(pool), 400):
        case = pool[int(index)]
        data = serialize_message(ros_message(case)) if rng.random() < 0.5 else encode(case)
        assert_decoded(reader.read(data), case)


# --- malformed input -----------------------------------------------------------------------------
def _assert_rejected(reader: JointStateReader, data: bytes) -> None:
    with pytest.raises(JointStateCdrError):
        reader.read(data)


def test_every_truncation_is_rejected_by_fresh_and_warm_readers():
    for case in CASES[:60]:
        data = encode(case)  # ends exactly at the message's last byte
        warm = JointStateReader()
        warm.read(data)
        for length in range(len(data)):
            _assert_rejected(JointStateReader(), data[:length])
            _assert_rejected(warm, data[:length])
            assert_decoded(warm.read(data), case)  # and it still reads the whole one


def test_truncated_rclpy_bytes_are_rejected():
    for case in CASES[:30]:
        data = serialize_message(ros_message(case))
        end = len(encode(case))  # where the message really ends; rclpy may append bytes
        for length in range(end):
            _assert_rejected(JointStateReader(), data[:length])


@pytest.mark.parametrize("header", [b"\x00\x00\x00\x00", b"\x01\x00\x00\x00",
                                    b"\x00\x03\x00\x00", b"\x00\x07\x00\x00",
                                    b"\x00\x09\x00\x00", b"\xff\xff\x00\x00"])
def test_wrong_encapsulation_is_rejected(header):
    data = encode_joint_state(1, ["a", "b"], [1.0, 2.0])
    _assert_rejected(JointStateReader(), header + data[4:])


@pytest.mark.parametrize("header", [b"\x00\x00\x00\x00", b"\x00\x07\x00\x00"])
def test_wrong_encapsulation_is_rejected_by_a_warm_reader(header):
    data = encode_joint_state(1, ["a", "b"], [1.0, 2.0])
    reader = JointStateReader()
    reader.read(data)
    _assert_rejected(reader, header + data[4:])


def _with_uint32(data: bytes, offset: int, value: int) -> bytes:
    out = bytearray(data)
    struct.pack_into("<I", out, offset, value)
    return bytes(out)


def test_absurd_counts_and_lengths_are_rejected():
    data = encode_joint_state(1, ["ab", "c"], [1.0, 2.0], [3.0, 4.0], [5.0, 6.0], "f")
    # layout (absolute offsets): header 0..3, stamp 4..11, frame_id length at 12 ("f\0" = 2),
    # pad to 20: name count at 20, "ab\0" length at 24, "c\0" length at 32, position count
    # at 40, its doubles 8-aligned in the payload (absolute 44), velocity count at 60, effort
    # count at 84 (payload offsets are absolute minus the 4 header bytes).
    assert struct.unpack_from("<I", data, 20)[0] == 2
    assert struct.unpack_from("<I", data, 40)[0] == 2
    assert struct.unpack_from("<2d", data, 44) == (1.0, 2.0)
    assert struct.unpack_from("<I", data, 60)[0] == 2
    assert struct.unpack_from("<I", data, 84)[0] == 2
    assert len(data) == 4 + 104
    bad = [
        _with_uint32(data, 12, 0),  # a string without its terminator byte
        _with_uint32(data, 12, 0xFFFFFFFF),
        _with_uint32(data, 20, 0xFFFFFFFF),
        _with_uint32(data, 20, 100_001),
        _with_uint32(data, 20, 3),  # a third name eats the position count: counts from doubles
        _with_uint32(data, 24, 0x7FFFFFFF),
        _with_uint32(data, 40, 0xFFFFFFFF),
        _with_uint32(data, 40, 2**28),
        _with_uint32(data, 60, 0xFFFFFFFF),
        _with_uint32(data, 84, 3),
        _with_uint32(data, 84, 0x80000000),
    ]
    for variant in bad:
        _assert_rejected(JointStateReader(), variant)
        warm = JointStateReader()
        warm.read(data)
        _assert_rejected(warm, variant)


def test_a_zero_length_string_is_rejected():
    """A CDR string's length counts its terminating NUL, so 0 is never valid.

    Even where the rest would parse (frame_id length 0, then an empty name list and three
    empty arrays).
    """
    zero = struct.pack("<I", 0)
    well_formed = b"\x00\x01\x00\x00" + struct.pack("<iI", 1, 2) + struct.pack("<I", 1) + \
        b"\x00\x00\x00\x00" + zero * 4
    assert JointStateReader().read(well_formed).names == ()
    _assert_rejected(JointStateReader(), b"\x00\x01\x00\x00" + struct.pack("<iI", 1, 2) + zero * 5)
    name_zero = encode_joint_state(1, ["a"])  # name count at 20, "a" length at 24
    assert struct.unpack_from("<II", name_zero, 20) == (1, 2)
    _assert_rejected(JointStateReader(), _with_uint32(name_zero, 24, 0))


def test_random_corruption_raises_only_joint_state_cdr_error():
    rng = np.random.default_rng(99)
    sources = [encode(case) for case in CASES[:20]] + \
        [serialize_message(ros_message(case)) for case in CASES[:20]]
    warm = JointStateReader()
    decoded = rejected = 0
    for _ in range(3000):
        data = bytearray(sources[int(rng.integers(len(sources)))])
        for _ in range(int(rng.integers(1, 4))):
            data[int(rng.integers(len(data)))] = int(rng.integers(256))
        if rng.random() < 0.3:
            data = data[:int(rng.integers(len(data) + 1))]
        for reader in (warm, JointStateReader()):
            try:
                result = reader.read(bytes(data))
            except JointStateCdrError:
                rejected += 1
            else:
                decoded += 1
                assert isinstance(result.names, tuple)
                assert all(isinstance(name, str) for name in result.names)
    assert decoded and rejected  # both outcomes exercised


def test_random_bytes_raise_only_joint_state_cdr_error():
    rng = np.random.default_rng(5)
    for _ in range(2000):
        length = int(rng.integers(0, 120))
        data = b"\x00\x01\x00\x00"[: min(4, length)] + rng.bytes(max(0, length - 4))
        try:
            JointStateReader().read(data)
        except JointStateCdrError:
            pass


def test_invalid_utf8_names_do_not_raise_unicode_errors():
    data = bytearray(encode_joint_state(1, ["ab"], [1.0]))
    index = data.index(b"ab\x00")
    data[index] = 0xFF  # not UTF-8
    try:
        decoded = JointStateReader().read(bytes(data))
    except JointStateCdrError:
        return
    assert len(decoded.names) == 1
    np.testing.assert_array_equal(decoded.position, [1.0])


def test_interleaved_layouts_each_decode_as_their_own():
    """Two writers on one topic (states and malformed ones): each message reads as itself."""
    reader = JointStateReader()
    arm = list(baxter.RIGHT_ARM_JOINTS)
    good = encode_joint_state(1_000, arm, position=[0.5] * 7, velocity=[0.1] * 7,
                              effort=[2.0] * 7)
    short = encode_joint_state(2_000, arm, position=[0.25] * 5)
    other = encode_joint_state(3_000, ["head_pan"], position=[1.0], velocity=[0.0],
                               effort=[0.0])
    for _ in range(3):
        for data, stamp, positions, names in ((good, 1_000, [0.5] * 7, arm),
                                              (short, 2_000, [0.25] * 5, arm),
                                              (other, 3_000, [1.0], ["head_pan"])):
            message = reader.read(data)
            assert message.stamp_ns == stamp and list(message.names) == names
            assert message.position.tolist() == positions
    assert len(reader._placements) == 3  # each layout walked once, then kept


# --- the controller's batched /ptc/reference samples and diagnostics ---------------------------
def _trajectory(stamp_ns: int, names: list[str], task_ns: list[int],
                points: list[list[np.ndarray]], fields: tuple[str, ...]):
    """The batch as rclpy's own message."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    message = JointTrajectory()
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, NANOSECONDS)
    message.joint_names = names
    for task, arrays in zip(task_ns, points, strict=True):
        sec, nanosec = divmod(task, NANOSECONDS)
        message.points.append(JointTrajectoryPoint(
            **{field: values.tolist() for field, values in zip(fields, arrays, strict=True)},
            time_from_start=Duration(sec=sec, nanosec=nanosec)))
    return message


@pytest.mark.parametrize("fields", [("positions", "velocities", "accelerations"),
                                    ("positions",)])
@pytest.mark.parametrize("size", [1, 3, 10])
def test_sample_batches_are_what_rclpy_serialises_and_carry_each_stamp(fields, size):
    from trajectory_msgs.msg import JointTrajectory

    rng = np.random.default_rng(size)
    names = list(baxter.RIGHT_ARM_JOINTS) if len(fields) == 3 else \
        list(baxter.CONTROLLER_DIAGNOSTIC_CHANNELS)
    writer = SampleBatchWriter(names, fields, size)
    task_start = int(rng.integers(0, 2**31 * NANOSECONDS))
    task_ns = np.cumsum(rng.integers(1, 5, 2 * size + 1)) * 1_000_000  # states skipped too
    samples = [[rng.normal(0.0, 3.0, len(names)) for _ in fields] for _ in task_ns]
    messages = []
    for task, arrays in zip(task_ns.tolist(), samples, strict=True):
        data = writer.add(task_start + task, task, *arrays)
        if data is not None:
            messages.append(data)
    full, left = divmod(task_ns.size, size)
    assert len(messages) == full and writer.pending == left  # full batches, the rest kept
    if left:
        messages.append(writer.flush())
    assert writer.flush() is None
    stamps = []
    for index, data in enumerate(messages):
        chunk = slice(index * size, min((index + 1) * size, task_ns.size))
        expected = _trajectory(task_start + int(task_ns[chunk][0]), names,
                               task_ns[chunk].tolist(), samples[chunk], fields)
        assert deserialize_message(data, JointTrajectory) == expected
        rclpy_bytes = serialize_message(expected)
        # ... and the bytes are rclpy's but for its (garbage) padding
        assert all(data[i] == 0 for i in range(len(data)) if data[i] != rclpy_bytes[i])
        decoded = TYPESTORE.deserialize_cdr(data, "trajectory_msgs/msg/JointTrajectory")
        header = decoded.header.stamp.sec * NANOSECONDS + decoded.header.stamp.nanosec
        tfs = np.array([p.time_from_start.sec * NANOSECONDS + p.time_from_start.nanosec
                        for p in decoded.points])
        stamps += batch_point_stamps(np.full(tfs.size, header), tfs,
                                     np.full(tfs.size, tfs[0])).tolist()
    assert stamps == (task_start + task_ns).tolist()  # every sample's own stamp, exactly
    with pytest.raises(ValueError, match="at least one"):
        SampleBatchWriter(names, fields, 0)


# --- the controller's hot path: the arm's values of a state, validated in one go -----------------
def test_read_joints_is_read_then_gather_for_good_and_bad_states():
    from ptc_msgs_util.joint_map import JointMapError, arm_state_map

    rng = np.random.default_rng(5)
    names = list(baxter.BAXTER_JOINT_STATE_ORDER)
    arm = arm_state_map()
    reader = JointStateReader()
    shuffled = list(rng.permutation(names))
    for order in (names, shuffled, names):  # layouts come and go, each read as itself
        arrays = [rng.normal(size=len(order)) for _ in range(3)]
        data = encode_joint_state(123_456_789, order, *arrays)
        stamp, values = reader.read_joints(data, arm)
        message = reader.read(data)
        assert stamp == message.stamp_ns == 123_456_789
        for row, field in enumerate(("position", "velocity", "effort")):
            np.testing.assert_array_equal(values[row], arm.gather(
                message.names, getattr(message, field), field))
    no_effort = encode_joint_state(1, names, np.zeros(17), np.ones(17))
    _, values = reader.read_joints(no_effort, arm)
    assert np.isnan(values[2]).all() and (values[1] == 1.0).all()
    nan_on_the_arm = np.zeros(17)
    nan_on_the_arm[names.index("right_e0")] = np.nan
    bad = {
        r"non-finite velocity on \['right_e0'\]": encode_joint_state(1, names, np.zeros(17),
                                                                      nan_on_the_arm),
        "velocity has 0 values": encode_joint_state(1, names, np.zeros(17)),
        "effort has 3 values": encode_joint_state(1, names, np.zeros(17), np.zeros(17),
                                                  np.zeros(3)),
        "unknown joint names": encode_joint_state(1, [*names[:-1], "nose"], *[np.zeros(17)] * 3),
        "duplicate joint names": encode_joint_state(1, [*names[:-1], names[0]],
                                                    *[np.zeros(17)] * 3),
    }
    for reason, data in bad.items():
        with pytest.raises(JointMapError, match=reason):
            reader.read_joints(data, arm)
    # a NaN on a joint that is not the arm's is no fault (only the arm's values are read)
    head_nan = np.zeros(17)
    head_nan[names.index("head_pan")] = np.nan
    reader.read_joints(encode_joint_state(1, names, head_nan, np.zeros(17)), arm)
