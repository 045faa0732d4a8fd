"""The control loop driven by a FakeClock: deadline statistics counted exactly, packet accounting,
the watchdog, reconnect without a jump, the timeout fault, limits never left.

The interpolator is the real Ruckig one; the robot follows its command exactly and each step
takes a scripted time on the fake clock, so every late tick and overrun is placed by the test.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from c5g_client.config import ClientConfig
from c5g_client.interpolators import InterpolatorName
from c5g_client.kit import ComauKit
from c5g_client.limits import check_limits
from c5g_client.modality import Modality
from c5g_client.profile import RobotProfile, load_profile
from comau_description.kinematics import forward, zyz_deg_to_matrix
from lpc.assembly import Assembled, assemble
from lpc.clock import FakeClock
from lpc.kit import Period
from lpc.loop import ControlLoop, RunEnd
from lpc.report import RunSummary, write_trajectory
from lpc.summary import summarize
from lpc.warm import DryTick
from protocol import COMAU_MODES, Mode, Packet
from run_files.trajectory import read_trajectory
from tests.loop_doubles import ScriptedLink, TimedSim

PERIOD_NS = 2_000_000
PERIOD_S = PERIOD_NS / 1e9
ON_TIME_NS = 100_000


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


def joints(seq: int, values: np.ndarray | list[float]) -> Packet:
    return Packet(seq=seq, values=tuple(float(v) for v in values), mode=Mode.JOINTS)


def make_loop(
    profile: RobotProfile,
    *,
    ticks: int,
    exec_ns: Callable[[int], int] = lambda tick: ON_TIME_NS,
    packets: Callable[[int], list[Packet | None]] = lambda tick: [],
    connected: Callable[[int], bool] = lambda tick: True,
    fault_after_misses: int | None = None,
    stale_timeout_ms: float = 200.0,
    modality: Modality = Modality.CRCOPEN_POS_ABSOLUTE,
    interpolator: str = "ruckig",
    capacity_ticks: int | None = None,
    dry_tick: DryTick | None = None,
    warm: bool = True,
) -> tuple[ControlLoop, ScriptedLink]:
    """A loop on a fake clock, built by the composition root; each tick's deadline work takes
    `exec_ns(tick)`. With ``warm=False`` it has no dry tick (by default it has the real one, or
    `dry_tick`)."""
    assembled, link = make_assembled(
        profile, ticks=ticks, exec_ns=exec_ns, packets=packets, connected=connected,
        fault_after_misses=fault_after_misses, stale_timeout_ms=stale_timeout_ms,
        modality=modality, interpolator=interpolator, capacity_ticks=capacity_ticks,
        dry_tick=dry_tick, warm=warm,
    )  # fmt: skip
    return assembled.loop, link


def make_assembled(
    profile: RobotProfile,
    *,
    ticks: int,
    exec_ns: Callable[[int], int] = lambda tick: ON_TIME_NS,
    packets: Callable[[int], list[Packet | None]] = lambda tick: [],
    connected: Callable[[int], bool] = lambda tick: True,
    fault_after_misses: int | None = None,
    stale_timeout_ms: float = 200.0,
    modality: Modality = Modality.CRCOPEN_POS_ABSOLUTE,
    interpolator: str = "ruckig",
    capacity_ticks: int | None = None,
    dry_tick: DryTick | None = None,
    warm: bool = True,
) -> tuple[Assembled[Any, Any], ScriptedLink]:
    """`make_loop`'s loop as the root assembles it (its configuration, kit and parts too)."""
    clock = FakeClock(start_ns=1_000_000_000)
    link = TimedLink(clock, exec_ns, packets, connected=connected)
    config = ClientConfig(
        period_ms=PERIOD_NS / 1e6,
        duration_s=ticks * PERIOD_S,
        stale_timeout_ms=stale_timeout_ms,
        fault_after_misses=fault_after_misses,
        interpolator=InterpolatorName(interpolator),
        realtime=False,
    )
    # LISTEN is no --modality choice: the kit is given the modality itself.
    kit = dataclasses.replace(ComauKit.from_config(config, profile=profile), modality=modality)
    assembled = assemble(
        config,
        kit,
        clock=clock,
        link=link,
        sim=TimedSim(clock, lambda tick: 0, profile.home_rad),
        dry_tick=dry_tick if dry_tick is not None else warm,
        capacity_ticks=capacity_ticks,
    )
    return assembled, link


class TimedLink(ScriptedLink):
    """The scripted link whose poll takes `exec_ns(tick)`: the time of the tick's deadline work
    (the robot stand-in runs after the tick's end, in the slack, so it cannot carry it)."""

    def __init__(
        self,
        clock: FakeClock,
        exec_ns: Callable[[int], int],
        script: Callable[[int], list[Packet | None]],
        *,
        connected: Callable[[int], bool],
    ) -> None:
        super().__init__(script, connected=connected)
        self._clock = clock
        self._exec_ns = exec_ns
        self._polls = 0

    def poll(self, now_ns: int) -> Packet | None:
        self._clock.advance(self._exec_ns(self._polls))
        self._polls += 1
        return super().poll(now_ns)


def run(loop: ControlLoop) -> RunSummary:
    loop.run()
    return summarize(loop)


def identity_holds(summary: RunSummary) -> bool:
    p = summary.packets
    return p["received"] == (
        p["applied"] + p["superseded"] + p["stale"] + p["ignored"] + p["rejected"]
    )


def test_on_time_ticks_have_no_miss_and_exact_wake_latency(profile: RobotProfile) -> None:
    loop, _ = make_loop(profile, ticks=100)
    summary = run(loop)
    assert summary.ticks_total == 100
    assert summary.deadline_misses == 0
    assert summary.skipped_releases == 0
    log = summary.trace
    assert np.all(log.start_ns - log.release_ns == 0)
    assert np.all(log.end_ns - log.start_ns == ON_TIME_NS)
    assert np.all(np.diff(log.release_ns) == PERIOD_NS)


def test_late_ticks_and_overruns_are_counted_exactly(profile: RobotProfile) -> None:
    """Tick 10 overruns by half a period (a late next tick, no skip); tick 20 by more than two
    periods (two releases skipped, never run in a burst); ticks 30..32 in a row."""

    def exec_ns(tick: int) -> int:
        if tick == 10:
            return 2_500_000
        if tick == 20:
            return 5_100_000
        if tick in (30, 31, 32):
            return 2_100_000
        return ON_TIME_NS

    loop, _ = make_loop(profile, ticks=100, exec_ns=exec_ns)
    summary = run(loop)
    log = summary.trace
    assert summary.deadline_misses == 5
    assert summary.max_consecutive_misses == 3
    assert summary.skipped_releases == 2
    assert summary.ticks_total == 100 - 2
    wake_us = (log.start_ns - log.release_ns) // 1000
    assert wake_us[11] == 500  # released at 22 ms, started when tick 10 ended at 22.5 ms
    # After tick 20's overrun, releases 21 and 22 are skipped: the next tick runs at release 23.
    assert log.release_ns[21] - log.release_ns[20] == 3 * PERIOD_NS
    assert wake_us[21] == 0
    assert summary.faults == ()


def test_consecutive_misses_raise_the_timeout_fault_and_end_the_run_standing(
    profile: RobotProfile,
) -> None:
    """Three missed ticks in a row with a fault after 3: the timeout fault at the third, a smooth
    stop, no target applied any more, and the run ends once the robot stands, not at the end of
    its duration."""
    target = profile.home_rad + np.radians([20, 10, -10, 30, 20, 40])

    def exec_ns(tick: int) -> int:
        return 2_100_000 if 50 <= tick < 53 else ON_TIME_NS

    loop, _ = make_loop(
        profile,
        ticks=400,
        exec_ns=exec_ns,
        packets=lambda tick: [joints(tick + 1, target)],
        fault_after_misses=3,
    )
    summary = run(loop)
    assert [f.kind for f in summary.faults] == ["timeout"]
    fault = summary.faults[0]
    assert fault.tick == 52
    assert fault.detail == "3 consecutive missed cycles"
    assert any(pm.kind == "fault" and pm.tick == 52 for pm in summary.post_mortems)
    pm = next(pm for pm in summary.post_mortems if pm.kind == "fault")
    assert len(pm.ticks) == 50
    # After the fault no target is applied: every later packet is ignored, the robot stops.
    assert summary.packets["applied"] == 53
    assert summary.packets["ignored"] == summary.ticks_total - 53
    assert identity_holds(summary)
    assert loop.end_reason is RunEnd.FAULT
    assert 53 < summary.ticks_total < 400
    speed = np.abs(np.diff(summary.trace.cmd, axis=0)).max(axis=1) / PERIOD_S
    assert speed[52] > 0.1  # it was moving at the fault
    assert np.all(np.diff(speed[-20:]) < 0) and speed[-1] < 1e-3  # braked to a standstill
    assert check_limits(summary.trace.cmd, profile, PERIOD_S).ok


def test_the_timeout_fault_says_n_when_an_overrun_jumps_past_it(profile: RobotProfile) -> None:
    """Fault after 3: tick 50 is late (1 missed cycle), tick 51 overruns by 2.5 periods (2 more,
    and 2 releases skipped): 4 cycles lost by tick 52, the fault is raised there and is the one of
    3."""

    def exec_ns(tick: int) -> int:
        return {50: 2_100_000, 51: 5_100_000}.get(tick, ON_TIME_NS)

    loop, _ = make_loop(profile, ticks=100, exec_ns=exec_ns, fault_after_misses=3)
    summary = run(loop)
    (fault,) = summary.faults
    assert fault.tick == 52
    assert fault.detail == "3 consecutive missed cycles"
    assert summary.skipped_releases == 2
    assert loop.end_reason is RunEnd.FAULT


def test_a_run_ends_at_its_duration_or_when_stopped(profile: RobotProfile) -> None:
    loop, _ = make_loop(profile, ticks=30)
    assert loop.run() is RunEnd.DURATION
    assert loop.end_reason is RunEnd.DURATION and loop.ticks == 30

    loops: list[ControlLoop] = []

    def exec_ns(tick: int) -> int:
        if tick == 9:
            loops[0].request_stop()  # as a signal handler would, during tick 9
        return ON_TIME_NS

    stopping, _ = make_loop(profile, ticks=30, exec_ns=exec_ns)
    loops.append(stopping)
    assert stopping.run() is RunEnd.STOPPED
    assert stopping.ticks == 10 and stopping.faults == []


def test_accounting_identity_with_stale_rejected_superseded(profile: RobotProfile) -> None:
    home = profile.home_rad

    def packets(tick: int) -> list[Packet | None]:
        if tick == 0:
            return []
        if tick % 7 == 0:
            return [joints(3 * tick, home + 0.01), None, joints(3 * tick + 1, home)]
        if tick % 11 == 0:
            return [joints(1, home)]  # seq does not increase: stale
        return [joints(3 * tick, home + 0.001 * (tick % 5))]

    loop, link = make_loop(profile, ticks=200, packets=packets)
    summary = run(loop)
    p = summary.packets
    assert p["received"] == link.counters.received
    assert p["stale"] > 0 and p["rejected"] > 0 and p["superseded"] > 0
    assert identity_holds(summary)
    assert p["ignored"] == 0
    assert p["seq_gaps"] > 0


def test_listen_modality_ignores_every_packet(profile: RobotProfile) -> None:
    loop, _ = make_loop(
        profile,
        ticks=50,
        packets=lambda tick: [joints(tick + 1, profile.home_rad + 0.1)],
        modality=Modality.CRCOPEN_LISTEN,
    )
    summary = run(loop)
    assert summary.packets["ignored"] == 50
    assert summary.packets["applied"] == 0
    assert identity_holds(summary)
    assert np.allclose(summary.trace.cmd, profile.home_rad)


def test_out_of_limit_target_is_clamped_and_counted(profile: RobotProfile) -> None:
    beyond = profile.position_max_rad + 0.5
    loop, _ = make_loop(profile, ticks=1500, packets=lambda tick: [joints(tick + 1, beyond)])
    summary = run(loop)
    assert summary.packets["clamped"] == summary.packets["applied"] == 1500
    assert np.allclose(summary.trace.target[-1], profile.position_max_rad)
    assert check_limits(summary.trace.cmd, profile, PERIOD_S).ok


def test_silent_server_triggers_one_watchdog_hold_and_a_smooth_stop(
    profile: RobotProfile,
) -> None:
    """A moving target stops coming at tick 100: 200 ms later the robot brakes to standstill
    within its velocity and acceleration limits, counted once."""
    home = profile.home_rad
    swing = np.radians([60, 30, -30, 90, 60, 120])

    def packets(tick: int) -> list[Packet | None]:
        if tick >= 100:
            return []
        return [joints(tick + 1, home + swing * np.sin(tick / 40))]

    loop, _ = make_loop(profile, ticks=600, packets=packets)
    summary = run(loop)
    assert summary.link["watchdog_holds"] == 1
    hold = next(pm for pm in summary.post_mortems if pm.kind == "watchdog_hold")
    assert hold.tick == 99 + 101  # the first tick more than 200 ms after the last packet
    cmd = summary.trace.cmd
    velocity = np.diff(cmd, axis=0) / PERIOD_S
    assert np.abs(velocity[hold.tick - 1]).max() > 0.1  # it was still moving at the hold
    assert np.abs(velocity[-10:]).max() < 1e-9  # and stands still at the end
    assert check_limits(cmd, profile, PERIOD_S).ok


def test_reconnect_continues_without_a_jump(profile: RobotProfile) -> None:
    home = profile.home_rad
    swing = np.radians([40, 20, -20, 60, 40, 80])

    def connected(tick: int) -> bool:
        return not 150 <= tick < 260

    def packets(tick: int) -> list[Packet | None]:
        if tick < 150:
            return [joints(tick + 1, home + swing * np.sin(tick / 50))]
        # The restarted server's sequence starts again at 1; its operator stands still.
        return [joints(tick - 259, home - swing / 2)]

    loop, link = make_loop(profile, ticks=1000, packets=packets, connected=connected)
    summary = run(loop)
    assert link.counters.connects == 2 and link.counters.disconnects == 1
    assert summary.link["watchdog_holds"] == 1
    kinds = [pm.kind for pm in summary.post_mortems]
    assert "link_loss" in kinds and "watchdog_hold" in kinds
    assert summary.packets["applied"] == 150 + 740
    cmd = summary.trace.cmd
    check = check_limits(cmd, profile, PERIOD_S)
    assert check.ok, check.violations
    # Across the reconnect the command moves on from where it was (velocity and acceleration
    # within the limits above: no jump) and reaches the new target.
    assert np.abs(cmd[-1] - (home - swing / 2)).max() < 1e-9


@pytest.mark.parametrize("name", ["ruckig", "pid", "stop-and-go"])
def test_every_interpolator_stays_within_the_limits(profile: RobotProfile, name: str) -> None:
    home = profile.home_rad
    rng = np.random.default_rng(7)
    steps = rng.uniform(-1.0, 1.0, size=(40, 6))

    def packets(tick: int) -> list[Packet | None]:
        return [joints(tick + 1, home + steps[(tick // 25) % 40])]

    loop, _ = make_loop(profile, ticks=1000, packets=packets, interpolator=name)
    summary = run(loop)
    check = check_limits(summary.trace.cmd, profile, PERIOD_S)
    assert check.ok, check.violations


def test_additive_modality_adds_each_packet_to_the_target(profile: RobotProfile) -> None:
    step = np.full(6, 0.001)
    loop, _ = make_loop(
        profile,
        ticks=10,
        packets=lambda tick: [joints(tick + 1, step)],
        modality=Modality.CRCOPEN_POS_ADDITIVE,
    )
    summary = run(loop)
    assert np.allclose(summary.trace.target[-1], profile.home_rad + 10 * step)
    assert summary.trace.seq[-1] == 10


def cartesian(seq: int, values: list[float]) -> Packet:
    return Packet(seq=seq, values=tuple(values), mode=Mode.CARTESIAN)


def test_ik_targets_and_unreachable_poses_are_accounted(profile: RobotProfile) -> None:
    """An ``i`` packet's pose becomes the nearest joint solution; a pose out of reach becomes the
    nearest reachable one (SPEC 6 step 2): applied, counted in clamped and ik_brought_back, its
    wrist centre brought back along the line to the shoulder, its orientation kept."""
    reachable = [700.0, 100.0, 1000.0, 0.0, 180.0, 0.0]
    out_of_reach = [5000.0, 0.0, 0.0, 0.0, 180.0, 0.0]

    def packets(tick: int) -> list[Packet | None]:
        return [cartesian(tick + 1, out_of_reach if tick % 4 == 3 else reachable)]

    assembled, _ = make_assembled(profile, ticks=400, packets=packets)
    assembled.loop.run()
    extras = assembled.extras()  # the Comau kit's counts and section, as the session reports
    summary = summarize(assembled.loop, more_packets=extras.packets, more_sections=extras.sections)
    p = summary.packets
    assert (p["ik_unreachable"], p["rejected"], p["applied"]) == (0, 0, 400)
    assert p["clamped"] == p["ik_brought_back"] == 100
    assert identity_holds(summary)
    down = zyz_deg_to_matrix(0.0, 180.0, 0.0)
    position_m, rotation = forward(summary.trace.target[-2], profile.geometry)
    assert np.allclose(position_m * 1000.0, reachable[:3], atol=1e-6)
    assert np.allclose(rotation, down, atol=1e-9)
    position_m, rotation = forward(summary.trace.target[-1], profile.geometry)
    assert np.allclose(rotation, down, atol=1e-9)
    wrist = position_m - profile.geometry.c4_m * rotation[:, 2]
    asked = np.array(out_of_reach[:3]) / 1000.0 - profile.geometry.c4_m * down[:, 2]
    shoulder = np.array([profile.geometry.a1_m, 0.0, profile.geometry.c1_m])
    reach = profile.geometry.c2_m + math.hypot(profile.geometry.a2_m, profile.geometry.c3_m)
    assert np.linalg.norm(wrist - shoulder) == pytest.approx(reach - 1e-3, abs=1e-9)
    towards = (asked - shoulder) / np.linalg.norm(asked - shoulder)
    assert np.allclose((wrist - shoulder) / np.linalg.norm(wrist - shoulder), towards, atol=1e-9)
    section = summary.sections["ik_brought_back"]
    brought_back_mm = 1000.0 * float(np.linalg.norm(asked - wrist))
    assert section["max_mm"] == pytest.approx(brought_back_mm, rel=1e-9)
    assert section["count_by_mm"][">=1000"] == 100


def test_the_trajectory_csv_never_leaves_the_limits(profile: RobotProfile, tmp_path: Path) -> None:
    """Finite differences of the CSV's commands: positions inside the joint limits, velocity and
    acceleration within the profile's, for an operator jumping between far targets and beyond
    the limits."""
    rng = np.random.default_rng(11)
    span = profile.position_max_rad - profile.position_min_rad
    targets = profile.position_min_rad - 0.1 * span + rng.uniform(0, 1.2, (30, 6)) * span

    def packets(tick: int) -> list[Packet | None]:
        return [joints(tick + 1, targets[(tick // 60) % 30])]

    loop, _ = make_loop(profile, ticks=1800, packets=packets)
    summary = run(loop)
    path = tmp_path / "trajectory.csv"
    write_trajectory(path, summary)
    columns = read_trajectory(path)
    cmd = np.column_stack([columns[f"cmd_{i}"] for i in range(1, 7)])
    assert cmd.shape == (1800, 6)
    assert np.allclose(np.diff(columns["t_s"]), PERIOD_S)
    check = check_limits(cmd, profile, PERIOD_S)
    assert check.ok, check.violations
    assert summary.packets["clamped"] > 0
    # It did move far: a test that stands still would prove nothing.
    assert np.ptp(cmd, axis=0).min() > 0.1


def test_an_error_out_of_the_run_still_leaves_a_report_with_a_fault(
    profile: RobotProfile,
) -> None:
    def exec_ns(tick: int) -> int:
        if tick == 30:
            raise RuntimeError("physics client lost")
        return ON_TIME_NS

    loop, _ = make_loop(profile, ticks=100, exec_ns=exec_ns)
    with pytest.raises(RuntimeError):
        loop.run()
    loop.add_fault("internal_error", "RuntimeError: physics client lost")
    summary = summarize(loop)
    assert summary.ticks_total == 30
    assert [f.kind for f in summary.faults] == ["internal_error"]
    pm = summary.post_mortems[-1]
    assert pm.kind == "fault" and len(pm.ticks) == 30


def test_releases_skipped_past_the_end_are_not_counted(profile: RobotProfile) -> None:
    """The last tick overruns by more than two periods: the releases it skips beyond the run's
    end are not the run's, so ticks + skipped_releases is still duration / period."""

    def exec_ns(tick: int) -> int:
        return 5_100_000 if tick == 98 else ON_TIME_NS

    loop, _ = make_loop(profile, ticks=100, exec_ns=exec_ns)
    summary = run(loop)
    assert summary.ticks_total == 99
    assert summary.skipped_releases == 1
    assert summary.deadline_misses == 1


def test_a_record_smaller_than_the_run_grows_and_keeps_every_tick(profile: RobotProfile) -> None:
    """Without a duration the record starts small and grows by chunks: nothing is lost."""
    home = profile.home_rad

    def packets(tick: int) -> list[Packet | None]:
        return [joints(tick + 1, home + 0.001 * tick)] if tick < 100 else []

    loop, _ = make_loop(profile, ticks=500, packets=packets, capacity_ticks=64)
    summary = run(loop)
    assert len(summary.trace) == summary.ticks_total == 500
    assert np.all(np.diff(summary.trace.release_ns) == PERIOD_NS)
    assert list(summary.trace.seq[98:102]) == [99, 100, 100, 100]
    hold = next(pm for pm in summary.post_mortems if pm.kind == "watchdog_hold")
    assert len(hold.ticks) == 50 and int(hold.ticks.seq[-1]) == 100


def test_an_overrun_of_several_periods_counts_its_lost_cycles_for_the_fault(
    profile: RobotProfile,
) -> None:
    """One tick overruns by 2.5 periods: one miss and two skipped releases are three cycles the
    controller got no answer in, so a fault after 3 is raised at the next tick."""

    def exec_ns(tick: int) -> int:
        return 5_100_000 if tick == 40 else ON_TIME_NS

    loop, _ = make_loop(profile, ticks=100, exec_ns=exec_ns, fault_after_misses=3)
    summary = run(loop)
    assert summary.deadline_misses == 1
    assert summary.max_consecutive_misses == 1
    assert summary.skipped_releases == 2
    (fault,) = summary.faults
    assert fault.tick == 41
    assert fault.detail == "3 consecutive missed cycles"
    loop, _ = make_loop(profile, ticks=100, exec_ns=exec_ns, fault_after_misses=4)
    assert run(loop).faults == ()


class CountingDryTick(DryTick):
    """A dry tick that keeps the packet of each pass."""

    def __init__(self, **parts: Any) -> None:
        super().__init__(**parts)
        self.packets: list[Packet | None] = []

    def run(self, packet: Packet | None) -> None:
        self.packets.append(packet)
        super().run(packet)


def test_the_dry_tick_runs_before_each_release_and_changes_nothing(profile: RobotProfile) -> None:
    """The same scripted run with and without the dry tick: the same record and counts; the dry
    tick ran once a period, on the newest packet the link returned."""
    home = profile.home_rad
    swing = np.radians([40, 20, -20, 60, 40, 80])

    def packets(tick: int) -> list[Packet | None]:
        if tick % 16:
            return []
        if tick % 48 == 32:
            return [cartesian(tick + 1, [700.0, 100.0, 1000.0, 0.0, 180.0, 0.0])]
        return [joints(tick + 1, home + swing * np.sin(tick / 50))]

    shadow = ComauKit(profile=profile).make_shadow(Period(PERIOD_NS))
    dry = CountingDryTick(
        stage=shadow.stage,
        interpolator=shadow.interpolator,
        home_rad=profile.home_rad,
        modes=COMAU_MODES,
    )
    plain, _ = make_loop(profile, ticks=300, packets=packets, warm=False)
    warmed, _ = make_loop(profile, ticks=300, packets=packets, dry_tick=dry)
    a, b = run(plain), run(warmed)
    for name in ("release_ns", "start_ns", "end_ns", "seq", "target", "cmd", "meas"):
        assert np.array_equal(getattr(a.trace, name), getattr(b.trace, name)), name
    assert a.packets == b.packets and a.link == b.link
    assert a.packets["applied"] > 10
    # One pass per wait: before each of the 300 releases and before the one past the end.
    assert len(dry.packets) == b.ticks_total + 1 == 301
    assert dry.packets[0] is None
    assert dry.packets[-1] is not None and dry.packets[-1].seq == 16 * (299 // 16) + 1
