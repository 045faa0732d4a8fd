"""What the loop runs just before each release, against the real run: the link's read ahead on a
real loopback connection (bytes move into the stream's buffer; packets are decoded, counted and
dropped only by the next poll, within one budget a tick), and the dry tick, whose shadow
feed-forward takes the estimate's path that a moving operator's packets take."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from c5g_client.feedforward import VelocityFeedForward
from c5g_client.kit import ComauKit
from c5g_client.profile import load_profile
from lpc.components import PrefetchingLink
from lpc.kit import Period
from lpc.link import Link
from lpc.link_state import DropReason, LinkState
from lpc.warm import DryTick
from protocol import COMAU_MODES, PACKET_SIZE, Mode, Packet
from tests.test_link import YIELD_S, Driver, Peer, connect, good

PERIOD = Period(2_000_000)


def prefetch_until(link: Link, condition: Callable[[], bool], tries: int = 2000) -> None:
    """Read ahead until `condition` holds (the kernel moves loopback bytes within a few tries)."""
    for _ in range(tries):
        if condition():
            return
        link.prefetch()
        threading.Event().wait(YIELD_S)
    raise AssertionError(f"not met after {tries} reads ahead: {link.counters}")


def test_reading_ahead_moves_bytes_and_leaves_the_packets_to_the_poll() -> None:
    peer = Peer()
    try:
        with Link("127.0.0.1", peer.port, modes=COMAU_MODES) as link:
            assert isinstance(link, PrefetchingLink)
            link.prefetch()  # not connected yet: nothing to read
            driver = Driver(link)
            conn = connect(driver, peer)
            conn.sendall(good(1) + good(2) + good(3))
            prefetch_until(link, lambda: link.counters.bytes_received == 3 * PACKET_SIZE)
            assert link.counters.received == 0  # nothing decoded, nothing counted yet
            conn.sendall(good(4))
            threading.Event().wait(0.05)  # the last packet is in the kernel's buffer now
            packet = driver.tick()  # reads what came after the read ahead, decodes all four
            assert packet is not None and packet.seq == 4
            assert link.counters.received == 4 and link.counters.superseded == 3
            assert link.counters.bytes_received == 4 * PACKET_SIZE
    finally:
        peer.close()


def test_the_read_ahead_and_the_poll_share_one_budget_a_tick() -> None:
    peer = Peer()
    try:
        budget = 2 * PACKET_SIZE
        with Link("127.0.0.1", peer.port, modes=COMAU_MODES, max_bytes_per_tick=budget) as link:
            driver = Driver(link)
            conn = connect(driver, peer)
            conn.sendall(b"".join(good(seq) for seq in range(1, 6)))
            prefetch_until(link, lambda: link.counters.bytes_received == budget)
            for _ in range(5):
                link.prefetch()  # the budget of this tick is spent: nothing more is read
            assert link.counters.bytes_received == budget
            assert driver.tick() is not None and driver.packets[-1].seq == 2
            assert driver.bytes_per_tick[-1] == 0  # the poll read nothing more this tick
            # The next tick has a budget of its own again.
            driver.until(lambda: link.counters.received == 5)
            assert [p.seq for p in driver.packets] == [2, 4, 5]
            assert max(driver.bytes_per_tick) <= budget
    finally:
        peer.close()


def test_a_connection_that_ended_during_the_read_ahead_is_dropped_by_the_next_poll() -> None:
    peer = Peer()
    try:
        with Link("127.0.0.1", peer.port, modes=COMAU_MODES) as link:
            driver = Driver(link)
            conn = connect(driver, peer)
            conn.sendall(good(1) + good(2)[:20])  # a packet and part of the next, then the end
            conn.close()
            prefetch_until(link, lambda: link.counters.bytes_received == PACKET_SIZE + 20)
            for _ in range(20):
                link.prefetch()  # reads the end of the stream once, then waits for the poll
            assert link.state is LinkState.CONNECTED and link.counters.disconnects == 0
            packet = driver.tick()
            assert packet is not None and packet.seq == 1  # the packet before the end counts
            assert link.state is LinkState.DISCONNECTED and link.counters.disconnects == 1
            assert link.last_drop is DropReason.PEER_CLOSED
            assert link.counters.partial_bytes_dropped == 20
    finally:
        peer.close()


def dry_tick(kit: ComauKit) -> DryTick:
    shadow = kit.make_shadow(PERIOD)
    return DryTick(
        stage=shadow.stage,
        interpolator=shadow.interpolator,
        home_rad=kit.description.home_rad,
        modes=kit.link_policy.modes,
    )


def test_the_comau_dry_tick_warms_the_feedforward_estimate_and_its_ruckig_path() -> None:
    """The shadow interpolator is the one the loop runs (feed-forward by default), and the
    shadow targets move: each pass from the second on gives Ruckig a target with a velocity."""
    profile = load_profile()
    kit = ComauKit(profile=profile)
    shadow = kit.make_shadow(PERIOD)
    assert isinstance(shadow.interpolator, VelocityFeedForward)
    dry = DryTick(
        stage=shadow.stage,
        interpolator=shadow.interpolator,
        home_rad=kit.description.home_rad,
        modes=kit.link_policy.modes,
    )
    packet = Packet(seq=5, values=tuple(profile.home_rad.tolist()), mode=Mode.JOINTS)
    passes = 100
    for k in range(passes):
        dry.run(packet if k else None)
    # All but the first passes and the ramp's turns, where the slope is zero.
    assert shadow.interpolator.estimates >= 0.9 * passes
    assert np.any(np.asarray(shadow.interpolator.velocity) != 0.0)


def test_a_dry_tick_without_feedforward_runs_too() -> None:
    kit = ComauKit(profile=load_profile(), feedforward="none")
    dry = dry_tick(kit)
    for _ in range(3):
        dry.run(None)
