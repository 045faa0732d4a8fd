"""The composition root: a loop configuration and a robot kit turned into a ready `ControlLoop`.

Every loop is built here, for every robot: by the command lines (`c5g-client`, `nao-client`), the
benchmarks and the tests. The root reads the period once (``config.period_ns``, as a `Period`)
and builds every part from that one value: the periodic timer (and from it the loop's deadlines
and record), the state stream, and the kit's robot stand-in, interpolator and dry-tick parts. A
kit holds no period of its own (`lpc.kit`), so no two parts of a loop can run at different
periods.

What the root builds, in this order: the state stream (``--state-port``; opened first, so that a
port in use is a `ConfigError` before the robot loads), the link (with the kit's `LinkPolicy`),
the robot stand-in (``kit.open_sim``; a stand-in with a floating base,
`lpc.components.FloorPoseSource`, has its floor pose bound to the state stream, whose messages are
then version 2), the target stage and the interpolator (the kit's), the timer, the dry tick
(``kit.make_shadow``: every robot gets one), the loop, and the run's real-time settings
(`RealtimeSettings`, for `lpc.session.run`).

A part given to `assemble` replaces the one the root would build (a scripted link, a fake clock, a
robot stand-in that takes a scripted time); what the root opened, it closes
(`Assembled.close`, or the end of a ``with`` block)::

    with assemble(config, kit) as assembled:     # the real link and robot, closed at the end
        status = run(assembled, prog="c5g-client")

    loop = assemble(config, kit, clock=fake, link=scripted, sim=timed).loop  # nothing opened
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Generic

from lpc.clock import Clock
from lpc.components import FloorPoseSource, Interpolator, LinkLike
from lpc.config import LoopClientConfig
from lpc.kit import Period, RobotDescription, RobotKit, RunExtras, SimT, StageT
from lpc.link import Link
from lpc.loop import ControlLoop, LoopSettings
from lpc.override import OverrideInForce
from lpc.parts import LoopParts
from lpc.realtime import RealtimeSettings
from lpc.state_server import StateServer
from lpc.timer import PeriodicTimer
from lpc.warm import DryTick

__all__ = ["Assembled", "assemble"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Assembled(Generic[SimT, StageT]):
    """A ready loop, the parts it was built from, the robot kit and the configuration; closes
    what the root opened for it (the state stream, the link, the robot stand-in)."""

    config: LoopClientConfig
    robot: RobotKit[SimT, StageT]
    period: Period
    """The one period every part was built from."""
    parts: LoopParts[SimT, StageT]
    loop: ControlLoop
    realtime: RealtimeSettings
    """The run's real-time set-up (`lpc.realtime.realtime_session`)."""
    resources: contextlib.ExitStack = field(repr=False)
    """What the root opened, closed by `close`."""

    @property
    def description(self) -> RobotDescription:
        return self.robot.description

    def extras(self) -> RunExtras:
        """The robot's report and CSV extras (ask after the run, before `close`)."""
        return self.robot.run_extras(self.parts.sim, self.parts.stage)

    def close(self) -> None:
        """Close what the root opened, in reverse order (calling it again does nothing)."""
        self.resources.close()

    def __enter__(self) -> Assembled[SimT, StageT]:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def assemble(
    config: LoopClientConfig,
    robot: RobotKit[SimT, StageT],
    *,
    clock: Clock | None = None,
    link: LinkLike | None = None,
    sim: SimT | None = None,
    stage: StageT | None = None,
    interpolator: Interpolator | None = None,
    state: StateServer | None = None,
    dry_tick: DryTick | bool = True,
    capacity_ticks: int | None = None,
) -> Assembled[SimT, StageT]:
    """The loop of `config` for `robot`; each part given is used instead of the one the root
    would build (module docstring). `dry_tick`: True the kit's, False none, or the one given;
    `capacity_ticks`: the first chunk of the record (default: the whole run when its duration
    is known). Raises `ConfigError` (a state port in use, a host that does not resolve, a TLS CA
    file that does not load) or the kit's errors, with nothing left open."""
    period = Period(config.period_ns)
    policy = robot.link_policy
    with contextlib.ExitStack() as resources:
        if state is None and config.state_port is not None:
            state = StateServer(
                host=config.state_host,
                port=config.state_port,
                rate_hz=config.state_rate_in_effect_hz,
                period_ns=period.ns,
                override=OverrideInForce(config.override_timeout_ms),
            )
            state.open()  # a port in use is a ConfigError now, before the robot is loaded
            resources.callback(state.close)
        if link is None:
            real_link = Link(
                config.host,
                config.port,
                modes=policy.modes,
                max_bytes_per_tick=policy.max_bytes_per_tick,
                tls_ca=config.tls_ca,
                tls_server_hostname=config.tls_server_name,
            )
            resources.callback(real_link.close)
            link = real_link
        if sim is None:
            sim = resources.enter_context(robot.open_sim(period, link=link, gui=config.gui))
        if state is not None and isinstance(sim, FloorPoseSource):
            state.bind_floor(sim.floor_pose)  # a floating base: version 2 messages carry it
        stage = stage if stage is not None else robot.make_stage(sim)
        interpolator = interpolator if interpolator is not None else robot.make_interpolator(period)
        timer = PeriodicTimer(period.ns, spin_ns=config.spin_ns, clock=clock)
        if dry_tick is True:
            shadow = robot.make_shadow(period)
            dry: DryTick | None = DryTick(
                stage=shadow.stage,
                interpolator=shadow.interpolator,
                home_rad=robot.description.home_rad,
                modes=policy.modes,
            )
        else:
            dry = dry_tick if isinstance(dry_tick, DryTick) else None
        parts = LoopParts(
            timer=timer,
            link=link,
            stage=stage,
            interpolator=interpolator,
            sim=sim,
            state=state,
            dry_tick=dry,
        )
        loop = ControlLoop(
            settings=LoopSettings(
                stale_timeout_ns=config.stale_timeout_ns,
                duration_ns=config.duration_ns,
                fault_after_misses=config.fault_after_misses,
                capacity_ticks=capacity_ticks,
            ),
            parts=parts,
        )
        realtime = RealtimeSettings(
            realtime=config.realtime,
            priority=config.priority,
            cpu=config.cpu,
            mlock=config.mlock,
            dma_latency=config.dma_latency,
        )
        return Assembled(
            config=config,
            robot=robot,
            period=period,
            parts=parts,
            loop=loop,
            realtime=realtime,
            resources=resources.pop_all(),
        )
