"""The state stream and the override inside the control loop, on a FakeClock with the real
Ruckig interpolator and a real observer socket: exact, tick by tick."""

from __future__ import annotations

import socket
from collections.abc import Iterator

import numpy as np
import pytest

from c5g_client.config import ClientConfig
from c5g_client.kit import ComauKit
from c5g_client.profile import RobotProfile, load_profile
from lpc.assembly import assemble
from lpc.clock import FakeClock
from lpc.loop import ControlLoop
from lpc.override import OverrideInForce
from lpc.state_server import StateServer
from lpc.summary import summarize
from protocol import Mode, Packet
from protocol.state import OverrideMessage, StateMessage, encode_override, state_reader
from tests.loop_doubles import ScriptedLink, TimedSim

PERIOD_NS = 2_000_000
PERIOD_S = PERIOD_NS / 1e9
TICKS = 1500
# The fake clock runs far faster than the observer's real one: no timeout unless a test jumps.
NEVER_MS = 1e9
FAR = np.array([1.5, 0.6, -0.9, 1.0, 0.5, 0.0])


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


def packets(tick: int) -> list[Packet | None]:
    """A target far away at tick 10, then again every 30 ticks (the operator holds still)."""
    if tick >= 10 and tick % 30 == 10:
        return [Packet(seq=1 + tick // 30, values=tuple(FAR), mode=Mode.JOINTS)]
    return []


def make_loop(
    profile: RobotProfile, state: StateServer | None, clock: FakeClock, ticks: int = TICKS
) -> ControlLoop:
    """The loop as the root builds it, on `clock`, without a dry tick or feed-forward: plain
    Ruckig, so that the override's effect on it is exact."""
    config = ClientConfig(
        period_ms=PERIOD_NS / 1e6,
        duration_s=ticks * PERIOD_S,
        stale_timeout_ms=1e6,
        feedforward="none",
        realtime=False,
    )
    return assemble(
        config,
        ComauKit.from_config(config, profile=profile),
        clock=clock,
        link=ScriptedLink(packets),
        sim=TimedSim(clock, lambda tick: 100_000, profile.home_rad),
        state=state,
        dry_tick=False,
    ).loop


@pytest.fixture
def server() -> Iterator[StateServer]:
    with StateServer(
        host="127.0.0.1", port=0, rate_hz=100.0, period_ns=PERIOD_NS,
        override=OverrideInForce(NEVER_MS),
    ) as srv:  # fmt: skip
        yield srv


def read_all(sock: socket.socket) -> list[StateMessage]:
    sock.settimeout(0.5)
    reader = state_reader()
    with_data = True
    while with_data:
        try:
            data = sock.recv(1 << 20)
        except TimeoutError:
            break
        with_data = bool(data)
        reader.feed(data)
    out = []
    while (message := reader.next_message()) is not None:
        out.append(message)
    return out


def test_an_observer_at_full_override_changes_nothing_and_sees_every_state(
    profile: RobotProfile, server: StateServer
) -> None:
    alone = make_loop(profile, None, FakeClock(start_ns=10**9))
    alone.run()
    reference = summarize(alone).trace
    with socket.create_connection(("127.0.0.1", server.port)) as sock:
        sock.sendall(encode_override(OverrideMessage(seq=1, override_pct=100.0)))
        watched = make_loop(profile, server, FakeClock(start_ns=10**9))
        watched.run()
        states = read_all(sock)
    trace = summarize(watched).trace
    np.testing.assert_array_equal(trace.cmd, reference.cmd)
    np.testing.assert_array_equal(trace.meas, reference.meas)
    assert np.all(trace.override_pct == 100.0)
    assert watched.override.updates == 1
    # One state per 5 ticks from the first after the connection was taken (tick 1), each the
    # tick's own values.
    assert [s.tick for s in states] == list(range(5, TICKS, 5))
    for s in states[::20]:
        assert s.measured_rad == tuple(trace.meas[s.tick])
        assert s.commanded_rad == tuple(trace.cmd[s.tick])
        assert s.target_rad == tuple(trace.target[s.tick])
        assert s.release_ns == int(trace.release_ns[s.tick])
        assert s.modality.name == "CRCOPEN_POS_ABSOLUTE"
    report = summarize(watched)
    assert report.sections["state_stream"]["messages_sent"] == len(states)
    assert report.sections["override"]["min_pct"] == 100.0


def test_an_override_slows_the_robot_along_its_limits(profile: RobotProfile) -> None:
    # 10 states a second: this observer does not read, and must not be dropped for it here.
    with StateServer(
        host="127.0.0.1", port=0, rate_hz=10.0, period_ns=PERIOD_NS,
        override=OverrideInForce(NEVER_MS),
    ) as server, socket.create_connection(("127.0.0.1", server.port)) as sock:  # fmt: skip
        sock.sendall(encode_override(OverrideMessage(seq=1, override_pct=25.0)))
        loop = make_loop(profile, server, FakeClock(start_ns=10**9), ticks=4000)
        loop.run()
    trace = summarize(loop).trace
    assert np.all(trace.override_pct[51:] == 25.0)  # taken in at tick 51 (10 Hz: every 50)
    speed = np.abs(np.diff(trace.cmd, axis=0)) / PERIOD_S
    assert np.all(speed <= 0.25 * profile.max_velocity_rad_s * 1.02 + 1e-9)
    assert np.max(speed[:, 0]) > 0.2 * profile.max_velocity_rad_s[0]  # slowed, not stopped
    np.testing.assert_allclose(trace.cmd[-1], FAR, atol=1e-6)  # and it arrives
    assert summarize(loop).sections["override"]["time_below_100_s"] > 7.0


def test_a_silent_override_observer_stops_the_robot_smoothly(profile: RobotProfile) -> None:
    with StateServer(
        host="127.0.0.1", port=0, rate_hz=100.0, period_ns=PERIOD_NS,
        override=OverrideInForce(200.0),
    ) as srv, socket.create_connection(("127.0.0.1", srv.port)) as sock:  # fmt: skip
        sock.sendall(encode_override(OverrideMessage(seq=1, override_pct=100.0)))
        loop = make_loop(profile, srv, FakeClock(start_ns=10**9), ticks=1500)
        loop.run()
    report = summarize(loop)
    trace = report.trace
    override = trace.override_pct
    # 200 ms (100 ticks of the fake clock) after the override was read (the intake after the
    # connection was taken: tick 6), checked at the intakes (every 5 ticks): 0, once.
    timeout_tick = int(np.argmax(override == 0.0))
    assert 106 <= timeout_tick <= 112
    assert np.all(override[timeout_tick:] == 0.0)
    assert report.sections["override"]["timeouts"] == 1
    velocity = np.diff(trace.cmd, axis=0) / PERIOD_S
    acceleration = np.diff(velocity, axis=0) / PERIOD_S
    assert np.all(np.abs(acceleration) <= profile.max_acceleration_rad_s2 * 1.02 + 1e-6)
    assert np.all(np.abs(velocity[-200:]) < 1e-9)  # standing before the target
    assert np.max(np.abs(trace.cmd[-1] - FAR)) > 0.1
