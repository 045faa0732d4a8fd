"""The composition root: a configuration becomes the loop a run uses; given parts replace real ones;
the real link and robot are closed at the end of the block."""

from __future__ import annotations

import socket
import time

import numpy as np
import pybullet
import pytest

from c5g_client.config import ClientConfig, ModalityName
from c5g_client.feedforward import VelocityFeedForward
from c5g_client.interpolators import (
    InterpolatorName,
    PidInterpolator,
    RuckigInterpolator,
    StopAndGoInterpolator,
)
from c5g_client.profile import RobotProfile, load_profile
from lpc.assembly import build_loop, build_parts, open_loop
from lpc.clock import FakeClock
from tests.loop_doubles import ScriptedLink, TimedSim

CONNECT_TIMEOUT_S = 10.0


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


@pytest.mark.parametrize(
    ("name", "kind"),
    [
        (InterpolatorName.RUCKIG, RuckigInterpolator),
        (InterpolatorName.PID, PidInterpolator),
        (InterpolatorName.STOP_AND_GO, StopAndGoInterpolator),
    ],
)
def test_the_configured_interpolator_is_built(
    profile: RobotProfile, name: InterpolatorName, kind: type
) -> None:
    clock = FakeClock(start_ns=0)
    sim = TimedSim(clock, lambda tick: 0, profile.home_rad)
    parts = build_parts(
        ClientConfig(interpolator=name, feedforward="none"),
        profile=profile,
        clock=clock,
        link=ScriptedLink(lambda tick: []),
        sim=sim,
    )
    assert isinstance(parts.interpolator, kind)


def test_ruckig_gets_the_velocity_feedforward_by_default(profile: RobotProfile) -> None:
    clock = FakeClock(start_ns=0)
    parts = build_parts(
        ClientConfig(),
        profile=profile,
        clock=clock,
        link=ScriptedLink(lambda tick: []),
        sim=TimedSim(clock, lambda tick: 0, profile.home_rad),
    )
    assert isinstance(parts.interpolator, VelocityFeedForward)
    assert isinstance(parts.interpolator.inner, RuckigInterpolator)


def test_the_configured_modality_is_entered_at_start(profile: RobotProfile) -> None:
    clock = FakeClock(start_ns=0)
    sim = TimedSim(clock, lambda tick: 0, profile.home_rad)
    config = ClientConfig(modality=ModalityName.RELATIVE, duration_s=0.02, period_ms=4.0)
    parts = build_parts(
        config, profile=profile, clock=clock, link=ScriptedLink(lambda tick: []), sim=sim
    )
    loop = build_loop(config, parts)
    assert loop.stage.modality_name == "CRCOPEN_LISTEN"
    loop.run()
    assert loop.stage.modality_name == "CRCOPEN_POS_RELATIVE"
    log = loop.recorder.log()
    assert np.all(np.diff(log.release_ns) == 4_000_000)  # the configured period
    assert loop.ticks == 5


def test_open_loop_closes_the_link_and_the_robot(profile: RobotProfile) -> None:
    with socket.create_server(("127.0.0.1", 0)) as listener:
        port = listener.getsockname()[1]
        config = ClientConfig(port=port)
        with open_loop(config, profile=profile) as assembled:
            link, sim = assembled.parts.link, assembled.parts.sim
            deadline = time.monotonic() + CONNECT_TIMEOUT_S
            while not link.connected and time.monotonic() < deadline:
                link.poll(time.monotonic_ns())
                time.sleep(0.001)
            assert link.connected
            peer, _ = listener.accept()
        with peer:
            peer.settimeout(CONNECT_TIMEOUT_S)
            assert peer.recv(1) == b""  # the client closed its end
    with pytest.raises(pybullet.error):
        sim.read_positions(np.zeros(6))
