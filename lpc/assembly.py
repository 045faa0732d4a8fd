"""The composition root: a client configuration turned into a ready `ControlLoop`.

The command line, the benchmarks and the tests build their loops here and nowhere else. Each part
comes from the configuration (`ClientConfig`): the robot profile, the clock and the periodic timer,
the link to the server, the target stage (IK, modality, limits), the interpolator, the pybullet
robot, the dry tick that warms the caches before each release and the state stream
(``--state-port``). A part given to `build_parts` replaces the real one (a scripted link, a fake
clock, a robot that takes a scripted time), the rest is built as a run would build it::

    with open_loop(config) as assembled:        # real link and robot, closed on the way out
        assembled.loop.run()

    parts = build_parts(config, clock=fake, link=scripted, sim=timed)   # tests: nothing to close
    loop = build_loop(config, parts)
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

from c5g_client.config import ClientConfig, LoopClientConfig, ModalityName
from c5g_client.feedforward import with_feedforward
from c5g_client.interpolators import Interpolator, make_interpolator
from c5g_client.modality import Modality
from c5g_client.profile import RobotProfile, load_profile
from c5g_client.sim import RobotSim
from c5g_client.target import JointTargetStage
from lpc.clock import Clock
from lpc.components import LinkLike, SimLike, TargetStage
from lpc.link import Link
from lpc.loop import ControlLoop, LoopSettings
from lpc.override import OverrideInForce
from lpc.state_server import StateServer
from lpc.timer import PeriodicTimer
from lpc.warm import DryTick

MODALITY_BY_NAME = {
    ModalityName.ABSOLUTE: Modality.CRCOPEN_POS_ABSOLUTE,
    ModalityName.RELATIVE: Modality.CRCOPEN_POS_RELATIVE,
    ModalityName.ADDITIVE: Modality.CRCOPEN_POS_ADDITIVE,
}
"""The C5G modality that `--modality` enters from LISTEN at start."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopParts:
    """What a `ControlLoop` is made of (the timer's clock is the loop's clock)."""

    profile: RobotProfile
    timer: PeriodicTimer
    link: LinkLike
    stage: TargetStage
    interpolator: Interpolator
    sim: SimLike
    state: StateServer | None = None
    """The state stream (``--state-port``), opened; None when off."""
    dry_tick: DryTick | None = None
    """Shadow parts run before each release to keep the caches warm (`lpc.warm`)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Assembled:
    """A ready loop and the parts it was built from."""

    loop: ControlLoop
    parts: LoopParts


def loop_settings(config: LoopClientConfig, *, capacity_ticks: int | None = None) -> LoopSettings:
    """What the loop takes of the configuration, in integer nanoseconds."""
    return LoopSettings(
        stale_timeout_ns=config.stale_timeout_ns,
        duration_ns=round(config.duration_s * 1e9) if config.duration_s is not None else None,
        fault_after_misses=config.fault_after_misses,
        capacity_ticks=capacity_ticks,
    )


def make_link(config: ClientConfig) -> Link:
    """The link to the configured server (not yet connected; `close()` it)."""
    return Link(
        config.host,
        config.port,
        tls_ca=config.tls_ca,
        tls_server_hostname=config.tls_server_name,
    )


def make_state(config: ClientConfig) -> StateServer | None:
    """The state stream of ``--state-port`` (not yet open: `open()` and `close()` it)."""
    if config.state_port is None:
        return None
    return StateServer(
        host=config.state_host,
        port=config.state_port,
        rate_hz=config.state_rate_hz,
        period_ns=config.period_ns,
        override=OverrideInForce(config.override_timeout_ms),
    )


def make_sim(config: ClientConfig, profile: RobotProfile) -> RobotSim:
    """The pybullet robot at the configured period (`close()` it)."""
    return RobotSim(profile, config.period_s, gui=config.gui)


def make_configured_interpolator(config: ClientConfig, profile: RobotProfile) -> Interpolator:
    """The configured interpolator, with velocity feed-forward when `--feedforward velocity`."""
    return with_feedforward(
        config.feedforward,
        make_interpolator(config.interpolator.value, profile, config.period_s),
        profile,
        config.period_s,
        window=config.feedforward_window,
        lead=config.feedforward_lead,
        overshoot_deg=config.feedforward_overshoot_deg,
    )


def build_parts(
    config: ClientConfig,
    *,
    profile: RobotProfile | None = None,
    clock: Clock | None = None,
    link: LinkLike | None = None,
    stage: TargetStage | None = None,
    interpolator: Interpolator | None = None,
    sim: SimLike | None = None,
    state: StateServer | None = None,
    dry_tick: DryTick | None = None,
) -> LoopParts:
    """The parts of a loop for ``config``; each one given is used instead of the real one.

    The link and the robot, when not given, are opened here and must be closed by the caller
    (`open_loop` does it).
    """
    profile = profile if profile is not None else load_profile(config.profile_path)
    link = link if link is not None else make_link(config)
    return LoopParts(
        profile=profile,
        timer=PeriodicTimer(config.period_ns, spin_ns=config.spin_ns, clock=clock),
        link=link,
        stage=(
            stage
            if stage is not None
            else JointTargetStage(profile, MODALITY_BY_NAME[config.modality])
        ),
        interpolator=(
            interpolator
            if interpolator is not None
            else make_configured_interpolator(config, profile)
        ),
        sim=sim if sim is not None else make_sim(config, profile),
        state=state,
        dry_tick=(
            dry_tick
            if dry_tick is not None
            else DryTick.like(
                profile,
                MODALITY_BY_NAME[config.modality],
                config.interpolator.value,
                config.period_s,
                link=link,
            )
        ),
    )


def build_loop(
    config: ClientConfig, parts: LoopParts, *, capacity_ticks: int | None = None
) -> ControlLoop:
    """The loop of ``parts`` with the configuration's settings (``capacity_ticks``: the first
    chunk of the record, default the whole run when its duration is known)."""
    timer = parts.timer
    return ControlLoop(
        settings=loop_settings(config, capacity_ticks=capacity_ticks),
        clock=timer.clock,
        timer=timer,
        link=parts.link,
        stage=parts.stage,
        interpolator=parts.interpolator,
        sim=parts.sim,
        state=parts.state,
        dry_tick=parts.dry_tick,
    )


@contextlib.contextmanager
def open_loop(config: ClientConfig, *, profile: RobotProfile | None = None) -> Iterator[Assembled]:
    """The loop of a run: real link and robot, both closed when the block ends."""
    profile = profile if profile is not None else load_profile(config.profile_path)
    with contextlib.ExitStack() as resources:
        state = make_state(config)
        if state is not None:
            state.open()  # a port in use is a ConfigError now, before the robot is loaded
            resources.callback(state.close)
        sim = resources.enter_context(make_sim(config, profile))
        link = make_link(config)
        resources.callback(link.close)
        parts = build_parts(config, profile=profile, link=link, sim=sim, state=state)
        yield Assembled(loop=build_loop(config, parts), parts=parts)
