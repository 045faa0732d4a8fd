"""The dry tick's contact with the real run: `Link.warm` on a real loopback connection reads
nothing and changes nothing, and a dry tick given the link warms it each pass; a dry tick given
anything else leaves it alone."""

from __future__ import annotations

import time

from c5g_client.modality import Modality
from c5g_client.profile import load_profile
from lpc.link import Link
from lpc.warm import DryTick
from protocol import Mode, Packet, encode
from tests.test_link import Driver, Peer, connect

PERIOD_S = 0.002


def test_warming_the_link_reads_nothing() -> None:
    peer = Peer()
    try:
        with Link("127.0.0.1", peer.port) as link:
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


class CountingLink:
    def __init__(self) -> None:
        self.warmed = 0

    def warm(self) -> None:
        self.warmed += 1


def test_a_dry_tick_warms_a_warmable_link_each_pass_and_ignores_others() -> None:
    profile = load_profile()
    link = CountingLink()
    dry = DryTick.like(profile, Modality.CRCOPEN_POS_ABSOLUTE, "ruckig", PERIOD_S, link=link)
    packet = Packet(seq=5, values=tuple(profile.home_rad.tolist()), mode=Mode.JOINTS)
    for k in range(3):
        dry.run(packet if k else None)
    assert link.warmed == 3
    plain = DryTick.like(profile, Modality.CRCOPEN_POS_ABSOLUTE, "ruckig", PERIOD_S, link=object())
    plain.run(None)  # an object without warm(): left alone, no error
