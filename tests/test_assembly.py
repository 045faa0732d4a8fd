"""The composition root (`lpc.assemble`): a configuration and a robot kit become the loop a run
uses, for the Comau and the NAO alike; every part runs at the one period of the configuration;
given parts replace real ones; what the root opened is closed at the end of the block, and a
failure part-way leaves nothing open."""

from __future__ import annotations

import socket
import time
from typing import Any

import numpy as np
import pybullet
import pytest

from c5g_client.config import ALLOWED_PERIODS_MS as COMAU_PERIODS_MS
from c5g_client.config import ClientConfig, ModalityName
from c5g_client.feedforward import VelocityFeedForward
from c5g_client.interpolators import (
    InterpolatorName,
    PidInterpolator,
    RuckigInterpolator,
    StopAndGoInterpolator,
)
from c5g_client.kit import ComauKit
from c5g_client.profile import RobotProfile, load_profile
from lpc import Assembled, assemble
from lpc.clock import FakeClock
from lpc.config import LoopClientConfig
from lpc.errors import ConfigError
from lpc.kit import RobotKit
from lpc.link import DEFAULT_MAX_BYTES_PER_TICK, Link
from lpc.timer import DEFAULT_SPIN_NS
from nao_client.config import ALLOWED_PERIODS_MS as NAO_PERIODS_MS
from nao_client.config import DEFAULT_NAO_SPIN_US, NaoClientConfig
from nao_client.kit import NaoKit
from nao_client.profile import NaoProfile, load_nao_profile
from protocol import COMAU_MODES, NAO_MODES, PACKET_SIZE
from tests.conftest import free_port
from tests.loop_doubles import ScriptedLink, TimedSim

CONNECT_TIMEOUT_S = 10.0


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


@pytest.fixture(scope="module")
def nao_profile() -> NaoProfile:
    return load_nao_profile()


def scripted(config: ClientConfig, profile: RobotProfile) -> Assembled[Any, Any]:
    """The Comau loop of `config` with a scripted link and robot on a fake clock."""
    clock = FakeClock(start_ns=0)
    return assemble(
        config,
        ComauKit.from_config(config, profile=profile),
        clock=clock,
        link=ScriptedLink(lambda tick: []),
        sim=TimedSim(clock, lambda tick: 0, profile.home_rad),
    )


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
    assembled = scripted(ClientConfig(interpolator=name, feedforward="none"), profile)
    assert isinstance(assembled.parts.interpolator, kind)


def test_ruckig_gets_the_velocity_feedforward_by_default(profile: RobotProfile) -> None:
    interpolator = scripted(ClientConfig(), profile).parts.interpolator
    assert isinstance(interpolator, VelocityFeedForward)
    assert isinstance(interpolator.inner, RuckigInterpolator)


def test_the_configured_modality_is_entered_at_start(profile: RobotProfile) -> None:
    config = ClientConfig(modality=ModalityName.RELATIVE, duration_s=0.02, period_ms=4.0)
    loop = scripted(config, profile).loop
    assert loop.stage.modality_name == "CRCOPEN_LISTEN"
    loop.run()
    assert loop.stage.modality_name == "CRCOPEN_POS_RELATIVE"
    log = loop.recorder.log()
    assert np.all(np.diff(log.release_ns) == 4_000_000)  # the configured period
    assert loop.ticks == 5


def _physics_step_s(sim: Any) -> float:
    parameters = pybullet.getPhysicsEngineParameters(physicsClientId=sim.client_id)
    return float(parameters["fixedTimeStep"])


def _assert_one_period(assembled: Assembled[Any, Any], period_ms: float) -> None:
    period_ns = round(period_ms * 1e6)
    parts, loop = assembled.parts, assembled.loop
    assert assembled.period.ns == period_ns
    assert parts.timer.period_ns == period_ns
    assert loop.deadlines.period_ns == period_ns
    assert loop.recorder.period_ns == period_ns
    period_s = period_ns / 1e9
    assert _physics_step_s(parts.sim) == pytest.approx(period_s, rel=1e-12)
    assert parts.interpolator.period_s == pytest.approx(period_s, rel=1e-12)
    assert parts.dry_tick is not None
    state = parts.state
    assert state is not None
    # The stream's rate in ticks of this period: the default rate, or the loop's when lower.
    assert state.publish_every_ticks == max(
        1, round(1e9 / (min(100.0, 1e3 / period_ms) * period_ns))
    )


@pytest.mark.parametrize("period_ms", COMAU_PERIODS_MS)
def test_every_comau_part_runs_at_the_configured_period(
    profile: RobotProfile, period_ms: float
) -> None:
    """The timer, the deadlines, the record, the state stream, pybullet's step and Ruckig's
    (with its feed-forward) all come from the one period of the configuration."""
    config = ClientConfig(period_ms=period_ms, port=free_port(), state_port=free_port())
    with assemble(config, ComauKit.from_config(config, profile=profile)) as assembled:
        _assert_one_period(assembled, period_ms)
        interpolator = assembled.parts.interpolator
        assert isinstance(interpolator, VelocityFeedForward)
        assert interpolator.inner.period_s == interpolator.period_s


@pytest.mark.parametrize("period_ms", NAO_PERIODS_MS)
def test_every_nao_part_runs_at_the_configured_period(
    nao_profile: NaoProfile, period_ms: float
) -> None:
    config = NaoClientConfig(period_ms=period_ms, port=free_port(), state_port=free_port())
    with assemble(config, NaoKit.from_config(config, profile=nao_profile)) as assembled:
        _assert_one_period(assembled, period_ms)
        assert assembled.parts.sim.period_s == assembled.period.s


def test_the_nao_and_the_comau_are_built_by_the_same_root(
    profile: RobotProfile, nao_profile: NaoProfile
) -> None:
    """Each robot's link speaks its own modes and reads by its own policy; both get the dry tick
    and the state stream from the root."""
    comau_config = ClientConfig(port=free_port(), state_port=free_port())
    nao_config = NaoClientConfig(port=free_port(), state_port=free_port())
    kits: list[tuple[LoopClientConfig, RobotKit[Any, Any]]] = [
        (comau_config, ComauKit.from_config(comau_config, profile=profile)),
        (nao_config, NaoKit.from_config(nao_config, profile=nao_profile)),
    ]
    seen = []
    for config, kit in kits:
        with assemble(config, kit) as assembled:
            link = assembled.parts.link
            assert isinstance(link, Link)
            seen.append((link.modes, link.max_bytes_per_tick, assembled.parts.timer.spin_ns))
            assert assembled.parts.dry_tick is not None
            assert assembled.parts.state is not None
            assert assembled.loop.state is assembled.parts.state
            assert assembled.description == kit.description
    # Each robot spins long enough for its dry tick (lpc.timer, nao_client.config).
    assert seen == [
        (COMAU_MODES, DEFAULT_MAX_BYTES_PER_TICK, DEFAULT_SPIN_NS),
        (NAO_MODES, PACKET_SIZE, round(DEFAULT_NAO_SPIN_US * 1000)),
    ]


def test_the_root_closes_the_link_and_the_robot(profile: RobotProfile) -> None:
    with socket.create_server(("127.0.0.1", 0)) as listener:
        port = listener.getsockname()[1]
        config = ClientConfig(port=port)
        with assemble(config, ComauKit.from_config(config, profile=profile)) as assembled:
            link, sim = assembled.parts.link, assembled.parts.sim
            assert isinstance(link, Link)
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


def test_a_state_port_in_use_fails_before_the_robot_loads_and_leaves_nothing_open(
    profile: RobotProfile,
) -> None:
    class CountingKit(ComauKit):
        opened = 0

        def open_sim(self, period: Any, *, link: Any, gui: bool) -> Any:
            CountingKit.opened += 1
            return super().open_sim(period, link=link, gui=gui)

    with socket.create_server(("127.0.0.1", 0)) as taken:
        config = ClientConfig(state_port=taken.getsockname()[1])
        with pytest.raises(ConfigError, match="cannot listen for observers"):
            assemble(config, CountingKit(profile=profile))
    assert CountingKit.opened == 0


def test_a_robot_that_fails_to_load_closes_the_state_stream(profile: RobotProfile) -> None:
    """The state stream is open when the robot fails: the root closes it on the way out, so the
    port is free again."""

    class FailingKit(ComauKit):
        def open_sim(self, period: Any, *, link: Any, gui: bool) -> Any:
            raise ConfigError("no robot today")

    state_port = free_port()
    config = ClientConfig(state_port=state_port)
    with pytest.raises(ConfigError, match="no robot today"):
        assemble(config, FailingKit(profile=profile))
    with socket.create_server(("127.0.0.1", state_port)):
        pass  # bindable: the root closed its listener
