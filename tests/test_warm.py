"""The dry tick's contact with the real run: `Link.warm` on a real loopback connection reads
nothing and changes nothing, and a dry tick given the link warms it each pass; a dry tick given
anything else leaves it alone."""

from __future__ import annotations

import time

from c5g_client.kit import ComauKit
from c5g_client.profile import load_profile
from lpc.kit import Period
from lpc.link import Link
from lpc.warm import DryTick
from protocol import COMAU_MODES, Mode, Packet, encode
from tests.test_link import Driver, Peer, connect

PERIOD = Period(2_000_000)


def test_warming_the_link_reads_nothing() -> None:
    peer = Peer()
    try:
        with Link("127.0.0.1", peer.port, modes=COMAU_MODES) as link:
            link.warm()  # not connected yet: nothing to ask
            driver = Driver(link)
            conn = connect(driver, peer)
            conn.sendall(encode(Packet(seq=1, values=(0.1,) * 6, mode=Mode.JOINTS)))
            time.sleep(0.05)  # the packet is in the kernel's buffer now
            before = link.counters.as_dict()
            for _ in range(20):
                link.warm()
            assert link.counters.as_dict() == before
            driver.until(lambda: link.counters.received == 1)
            assert [p.seq for p in driver.packets] == [1]
    finally:
        peer.close()


def dry_tick(kit: ComauKit, link: object) -> DryTick:
    shadow = kit.make_shadow(PERIOD)
    return DryTick(
        stage=shadow.stage,
        interpolator=shadow.interpolator,
        home_rad=kit.description.home_rad,
        modes=kit.link_policy.modes,
        link=link,
    )


class CountingLink:
    def __init__(self) -> None:
        self.warmed = 0

    def warm(self) -> None:
        self.warmed += 1


def test_a_dry_tick_warms_a_warmable_link_each_pass_and_ignores_others() -> None:
    profile = load_profile()
    link = CountingLink()
    dry = dry_tick(ComauKit(profile=profile), link)
    packet = Packet(seq=5, values=tuple(profile.home_rad.tolist()), mode=Mode.JOINTS)
    for k in range(3):
        dry.run(packet if k else None)
    assert link.warmed == 3
    plain = dry_tick(ComauKit(profile=profile), object())
    plain.run(None)  # an object without warm(): left alone, no error
