"""The state stream's two messages: layout, codec, the stream reader and its error policy."""

from __future__ import annotations

import contextlib
import math
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from protocol.errors import FramingError, ProtocolError
from protocol.state import (
    OVERRIDE_SIZE,
    STATE_SIZE,
    STATE_V2_SIZE,
    FloorPose,
    InvalidMessageError,
    MessageSizeError,
    OverrideMessage,
    StateMessage,
    StateModality,
    StatePacker,
    UnknownVersionError,
    decode_override,
    decode_state,
    encode_override,
    encode_state,
    override_reader,
    state_reader,
)


def make_state(tick: int = 7, **changes: object) -> StateMessage:
    fields: dict[str, object] = {
        "tick": tick,
        "release_ns": 123_456_789_000 + tick,
        "seq": 42,
        "modality": StateModality.CRCOPEN_POS_ABSOLUTE,
        "holding": False,
        "faulted": False,
        "link_up": True,
        "override_pct": 62.5,
        "deadline_misses": 3,
        "measured_rad": (0.1, -0.2, -1.5, 0.0, 1.5, 0.0),
        "commanded_rad": (0.11, -0.19, -1.49, 0.01, 1.49, 0.0),
        "velocity_rad_s": (0.5, 0.0, -0.25, 0.0, 0.0, 0.0),
        "target_rad": (0.3, 0.0, -1.4, 0.0, 1.4, 0.0),
    }
    fields.update(changes)
    return StateMessage(**fields)  # type: ignore[arg-type]


def test_state_layout_byte_by_byte() -> None:
    data = encode_state(make_state(holding=True, faulted=True, link_up=False))
    assert len(data) == STATE_SIZE == 235
    assert data[0] == 1  # version
    assert data[1] == 1  # ABSOLUTE
    assert data[2] == 0b011  # holding, faulted, link down
    assert struct.unpack_from("<Q", data, 3)[0] == 7
    assert struct.unpack_from("<Q", data, 11)[0] == 123_456_789_007
    assert struct.unpack_from("<Q", data, 19)[0] == 42
    assert struct.unpack_from("<Q", data, 27)[0] == 3
    assert struct.unpack_from("<d", data, 35)[0] == 62.5
    assert struct.unpack_from("<6d", data, 43) == (0.1, -0.2, -1.5, 0.0, 1.5, 0.0)
    assert struct.unpack_from("<6d", data, 91)[0] == 0.11
    assert struct.unpack_from("<6d", data, 139)[0] == 0.5
    assert struct.unpack_from("<6d", data, 187)[0] == 0.3


def test_version_2_is_version_1_then_the_floor_pose() -> None:
    """A robot with a floating base: the same 235 bytes (its version byte 2), then x, y, yaw and
    the posture; a Comau message is the same bytes as before version 2 existed."""
    floor = FloorPose(x_m=0.25, y_m=-1.5, yaw_rad=0.75, posture=1)
    plain = make_state(modality=StateModality.NONE)
    data = encode_state(make_state(modality=StateModality.NONE, floor=floor))
    assert len(data) == STATE_V2_SIZE == 260
    assert data[0] == 2 and data[1] == 255  # version 2, modality NONE
    assert data[1:STATE_SIZE] == encode_state(plain)[1:]
    assert struct.unpack_from("<dddB", data, STATE_SIZE) == (0.25, -1.5, 0.75, 1)
    assert decode_state(data) == make_state(modality=StateModality.NONE, floor=floor)
    assert encode_state(make_state())[0] == 1  # no floor pose: version 1, 235 bytes


def test_the_reader_takes_both_versions_in_one_stream_byte_by_byte() -> None:
    floor = FloorPose(x_m=1.0, y_m=2.0, yaw_rad=-3.0, posture=0)
    messages = [make_state(1), make_state(2, floor=floor), make_state(3)]
    reader = state_reader()
    out = []
    for byte in b"".join(encode_state(m) for m in messages):
        reader.feed(bytes([byte]))
        if (got := reader.next_message()) is not None:
            out.append(got)
    assert out == messages


def test_a_bad_floor_pose_is_invalid_and_the_stream_stays_aligned() -> None:
    data = bytearray(encode_state(make_state(floor=FloorPose(x_m=0.0, y_m=0.0, yaw_rad=0.0))))
    struct.pack_into("<d", data, STATE_SIZE + 8, math.inf)
    reader = state_reader()
    reader.feed(bytes(data) + encode_state(make_state(2)))
    with pytest.raises(InvalidMessageError, match="y_m"):
        reader.next_message()
    assert reader.next_message() == make_state(2)
    with pytest.raises(InvalidMessageError):
        FloorPose(x_m=0.0, y_m=0.0, yaw_rad=0.0, posture=256)
    with pytest.raises(MessageSizeError):
        decode_state(bytes(data[:STATE_SIZE]))  # a version 2 message cut to version 1's size


def test_the_packer_writes_version_2_with_the_floor_pose_as_encode_does() -> None:
    floor = FloorPose(x_m=0.125, y_m=-0.5, yaw_rad=1.25, posture=1)
    message = make_state(modality=StateModality.NONE, floor=floor)
    packer = StatePacker(floor=True)
    view = packer.pack(
        tick=message.tick,
        release_ns=message.release_ns,
        seq=message.seq,
        modality=int(message.modality),
        flags=message.flags,
        override_pct=message.override_pct,
        deadline_misses=message.deadline_misses,
        measured_rad=np.array(message.measured_rad),
        commanded_rad=np.array(message.commanded_rad),
        velocity_rad_s=np.array(message.velocity_rad_s),
        target_rad=np.array(message.target_rad),
        floor_pose=np.array([0.125, -0.5, 1.25, 1.0]),
    )
    assert packer.version == 2
    assert bytes(view) == encode_state(message)


def test_override_layout_byte_by_byte() -> None:
    data = encode_override(OverrideMessage(seq=258, override_pct=25.0))
    assert len(data) == OVERRIDE_SIZE == 17
    assert data == b"\x01" + (258).to_bytes(8, "little") + struct.pack("<d", 25.0)


def test_state_round_trips_whole() -> None:
    message = make_state()
    assert decode_state(encode_state(message)) == message


def test_packer_writes_the_same_bytes_as_encode() -> None:
    message = make_state()
    packer = StatePacker()
    view = packer.pack(
        tick=message.tick,
        release_ns=message.release_ns,
        seq=message.seq,
        modality=int(message.modality),
        flags=message.flags,
        override_pct=message.override_pct,
        deadline_misses=message.deadline_misses,
        measured_rad=np.array(message.measured_rad),
        commanded_rad=np.array(message.commanded_rad),
        velocity_rad_s=np.array(message.velocity_rad_s),
        target_rad=np.array(message.target_rad),
    )
    assert bytes(view) == encode_state(message)


def test_state_reader_one_byte_at_a_time() -> None:
    messages = [make_state(tick) for tick in range(3)]
    reader = state_reader()
    out = []
    for byte in b"".join(encode_state(m) for m in messages):
        reader.feed(bytes([byte]))
        got = reader.next_message()
        if got is not None:
            out.append(got)
    assert out == messages
    assert reader.buffered_bytes == 0


def test_state_reader_keeps_trailing_bytes_for_later() -> None:
    reader = state_reader()
    second = encode_state(make_state(2))
    reader.feed(encode_state(make_state(1)) + second[:100])
    assert reader.next_message() == make_state(1)
    assert reader.next_message() is None
    assert reader.buffered_bytes == 100
    reader.feed(second[100:])
    assert reader.next_message() == make_state(2)


def test_override_reader_whole_bytewise_and_trailing() -> None:
    messages = [OverrideMessage(seq=s, override_pct=float(s)) for s in range(1, 5)]
    stream = b"".join(encode_override(m) for m in messages)
    whole = override_reader()
    whole.feed(stream + b"\x01\x02")
    assert [whole.next_message() for _ in range(4)] == messages
    assert whole.next_message() is None
    assert whole.buffered_bytes == 2
    bytewise = override_reader()
    got = []
    for byte in stream:
        bytewise.feed(bytes([byte]))
        message = bytewise.next_message()
        if message is not None:
            got.append(message)
    assert got == messages


@pytest.mark.parametrize("pct", [-0.5, 100.01, math.nan, math.inf])
def test_out_of_range_override_is_rejected_and_the_stream_stays_aligned(pct: float) -> None:
    reader = override_reader()
    bad = struct.pack("<BQd", 1, 1, pct)
    reader.feed(bad + encode_override(OverrideMessage(seq=2, override_pct=50.0)))
    with pytest.raises(InvalidMessageError):
        reader.next_message()
    assert reader.next_message() == OverrideMessage(seq=2, override_pct=50.0)


def test_an_unknown_state_version_breaks_the_reader_at_its_first_byte() -> None:
    reader = state_reader()
    reader.feed(b"\x03")
    with pytest.raises(UnknownVersionError, match="state version 3 is not 1 or 2") as info:
        reader.next_message()
    assert info.value.version == 3 and reader.broken


def test_unknown_version_breaks_the_reader() -> None:
    reader = override_reader()
    reader.feed(b"\x02" + bytes(16) + encode_override(OverrideMessage(seq=2, override_pct=5.0)))
    with pytest.raises(UnknownVersionError) as info:
        reader.next_message()
    assert info.value.version == 2
    assert reader.broken
    with pytest.raises(FramingError):
        reader.next_message()


def test_state_with_unknown_flag_or_modality_is_invalid() -> None:
    data = bytearray(encode_state(make_state()))
    data[2] = 0x80
    with pytest.raises(InvalidMessageError, match="flags"):
        decode_state(bytes(data))
    data[2] = 0
    data[1] = 9
    with pytest.raises(InvalidMessageError, match="modality"):
        decode_state(bytes(data))


def test_state_with_a_nan_joint_is_invalid() -> None:
    data = bytearray(encode_state(make_state()))
    struct.pack_into("<d", data, 91 + 8 * 2, math.nan)
    with pytest.raises(InvalidMessageError, match=r"commanded_rad\[2\]"):
        decode_state(bytes(data))


@pytest.mark.parametrize("size", [0, 16, 18])
def test_override_of_the_wrong_size_is_a_size_error(size: int) -> None:
    with pytest.raises(MessageSizeError):
        decode_override(bytes([1]) * size)


def test_state_of_the_wrong_size_is_a_size_error() -> None:
    with pytest.raises(MessageSizeError):
        decode_state(encode_state(make_state()) + b"\x00")


def test_construction_refuses_bad_values() -> None:
    with pytest.raises(InvalidMessageError):
        OverrideMessage(seq=-1, override_pct=5.0)
    with pytest.raises(InvalidMessageError):
        OverrideMessage(seq=1, override_pct=True)
    with pytest.raises(InvalidMessageError):
        make_state(measured_rad=(0.0,) * 5)
    with pytest.raises(InvalidMessageError):
        make_state(tick=2**64)


@given(st.binary(max_size=3 * STATE_SIZE))
def test_decoding_arbitrary_bytes_raises_only_protocol_errors(data: bytes) -> None:
    for size, decode in ((STATE_SIZE, decode_state), (OVERRIDE_SIZE, decode_override)):
        with contextlib.suppress(ProtocolError):
            decode(data[:size])
    reader = state_reader()
    reader.feed(data)
    while True:
        try:
            if reader.next_message() is None:
                break
        except InvalidMessageError:
            continue
        except FramingError:
            break


@given(
    st.integers(0, 2**64 - 1),
    st.floats(0.0, 100.0),
    st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=6, max_size=6),
)
def test_messages_round_trip(seq: int, pct: float, joints: list[float]) -> None:
    override = OverrideMessage(seq=seq, override_pct=pct)
    assert decode_override(encode_override(override)) == override
    state = make_state(seq=seq, override_pct=pct, target_rad=tuple(joints))
    assert decode_state(encode_state(state)) == state


def test_every_protocol_error_is_in_the_one_tree_drawn_in_the_package_docstring() -> None:
    import inspect

    import protocol
    import protocol.errors

    errors = [
        cls
        for _, cls in inspect.getmembers(protocol.errors, inspect.isclass)
        if issubclass(cls, Exception) and cls.__module__ == "protocol.errors"
    ]
    assert len(errors) >= 15
    tree = (protocol.__doc__ or "").split("Error tree::", 1)[1]
    for cls in errors:
        assert issubclass(cls, protocol.errors.ProtocolError), cls
        assert f" {cls.__name__} " in tree, f"{cls.__name__} is not drawn in the tree"
        assert getattr(protocol, cls.__name__) is cls  # exported by the package
