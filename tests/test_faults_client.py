"""The client's guarantees under faults, each checked with the fault-injection peer in real
processes: `teleop-faults --scenario NAME` and `c5g-client --no-realtime` on a free loopback port.

Each bundled scenario runs once per module (a run is a few seconds of real time); the tests below
read its client report, its per-tick CSV and the peer's summary of what it sent.

Finite differences of the commands are taken per tick, not per wall-clock period: the loop steps
the interpolator exactly once per tick, so consecutive rows are one interpolator period apart even
where a release was skipped (the timer never runs skipped releases in a burst).
"""

from __future__ import annotations

import json
import os
import select
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from c5g_client.limits import check_limits
from c5g_client.profile import load_profile
from lpc.link import DEFAULT_MAX_BYTES_PER_TICK
from lpc.report import POST_MORTEM_TICKS
from protocol import PACKET_SIZE
from run_files.trajectory import CSV_COLUMNS, read_trajectory
from teleop_faults.check import reported_value
from tests.conftest import ProcessGroup, free_port

FloatArray = npt.NDArray[np.float64]

PERIOD_S = 0.002
# Client run per scenario: the scenario's steps, its waits for reconnects, and a margin for the
# client to read the last packets before it ends (the peer holds the link open until then).
CLIENT_DURATION_S = {
    "nan-inf": 2.2,
    "bad-mode": 2.2,
    "seq-faults": 2.0,
    "fragmentation": 2.9,
    "burst": 1.8,
    "silence": 2.3,
    "link-loss": 2.2,
    "listener-down": 2.6,
    "everything": 4.0,
}
SCENARIOS = tuple(CLIENT_DURATION_S)
PEER_READY_TIMEOUT_S = 20.0
PROCESS_TIMEOUT_S = 60.0
# The most packets one tick can take: the link's read bound plus the partial packet left over.
PACKETS_PER_TICK_BOUND = (DEFAULT_MAX_BYTES_PER_TICK + PACKET_SIZE - 1) // PACKET_SIZE
# The CSV writes radians with 9 decimals: a command that did not move differs by this at most.
CSV_ROUNDING_RAD = 2e-9
# A joint velocity below this (rad/s) is at rest: two CSV roundings over one period.
AT_REST_RAD_S = 2 * CSV_ROUNDING_RAD / PERIOD_S

pytestmark = pytest.mark.slow


@dataclass(frozen=True, slots=True, kw_only=True)
class Run:
    name: str
    duration_s: float
    report: dict[str, Any]
    summary: dict[str, Any]
    t_s: FloatArray
    seq: FloatArray
    target: FloatArray
    cmd: FloatArray

    @property
    def velocity_rad_s(self) -> FloatArray:
        return np.diff(self.cmd, axis=0) / PERIOD_S

    def event_ticks(self, kind: str) -> list[int]:
        return [pm["tick"] for pm in self.report["post_mortem"] if pm["kind"] == kind]


def _wait_until_listening(stderr_fd: int, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    seen = b""
    while b"listening on" not in seen:
        remaining = deadline - time.monotonic()
        ready, _, _ = select.select([stderr_fd], [], [], max(0.0, remaining))
        if not ready:
            raise AssertionError(f"teleop-faults did not listen within {timeout_s} s: {seen!r}")
        chunk = os.read(stderr_fd, 4096)
        if not chunk:
            raise AssertionError(f"teleop-faults exited before listening: {seen!r}")
        seen += chunk


def run_scenario(group: ProcessGroup, name: str, workdir: Path) -> Run:
    port = free_port()
    summary_path = workdir / "summary.json"
    report_path = workdir / "report.json"
    csv_path = workdir / "trajectory.csv"
    # The peer checks the client's report against what it sent (teleop-faults --check).
    peer = group.start(
        "teleop-faults", "--scenario", name, "--port", str(port), "--summary", str(summary_path),
        "--log-level", "WARNING", "--accept-timeout-s", "30", "--hold-s", "30",
        "--check", str(report_path),
    )  # fmt: skip
    assert peer.stderr is not None
    _wait_until_listening(peer.stderr.fileno(), PEER_READY_TIMEOUT_S)
    duration_s = CLIENT_DURATION_S[name]
    client = group.start(
        "c5g-client", "--port", str(port), "--duration", str(duration_s), "--no-realtime",
        "--report", str(report_path), "--trajectory", str(csv_path),
    )  # fmt: skip
    _, client_err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == 0, client_err.decode()
    peer_out, peer_err = peer.communicate(timeout=PROCESS_TIMEOUT_S)
    assert peer.returncode == 0, (peer_out + peer_err).decode()
    columns = read_trajectory(csv_path)
    return Run(
        name=name,
        duration_s=duration_s,
        report=json.loads(report_path.read_text()),
        summary=json.loads(summary_path.read_text()),
        t_s=columns["t_s"],
        seq=columns["seq"],
        target=np.column_stack([columns[f"target_{i}"] for i in range(1, 7)]),
        cmd=np.column_stack([columns[f"cmd_{i}"] for i in range(1, 7)]),
    )


@pytest.fixture(scope="module")
def scenario_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Callable[[str], Run]]:
    """`scenario_run(name)`: the scenario's run, made on first use and kept for the module."""
    group = ProcessGroup()
    runs: dict[str, Run] = {}

    def get(name: str) -> Run:
        if name not in runs:
            runs[name] = run_scenario(group, name, tmp_path_factory.mktemp(name))
        return runs[name]

    try:
        yield get
    finally:
        group.close()


def _applied_at(run: Run, seq: int) -> bool:
    return bool(np.any(run.seq == seq))


def _rest_between(run: Run, first_tick: int, last_tick: int) -> bool:
    """Some tick in [first_tick, last_tick) has every joint at rest."""
    speed = np.abs(run.velocity_rad_s[first_tick:last_tick]).max(axis=1)
    return bool(speed.size) and float(speed.min()) <= AT_REST_RAD_S


def _next_applied_tick(run: Run, after_tick: int) -> int:
    """The first tick after `after_tick` whose applied seq changed (len if none)."""
    changed = np.flatnonzero(np.diff(run.seq[after_tick:]) != 0)
    return after_tick + int(changed[0]) + 1 if changed.size else len(run.seq)


# -- every scenario ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SCENARIOS)
def test_the_loop_keeps_its_period(scenario_run: Callable[[str], Run], name: str) -> None:
    run = scenario_run(name)
    report = run.report
    nominal = round(run.duration_s / PERIOD_S)
    # Every release of the run is either a tick or a skipped release: none is lost, none is run
    # twice or late in a burst. How many are skipped depends on the machine's load, not on the
    # faults (a shared 2-core machine running the suite skips up to a few percent at
    # SCHED_OTHER): the figure is printed, the 1 % target is a benchmark's (benchmarks/soak.py).
    assert report["ticks"] + report["skipped_releases"] == nominal
    print(f"{name}: ticks {report['ticks']} of {nominal}, misses {report['deadline_misses']}")
    assert len(run.t_s) == report["ticks"]
    # Every tick ran at a release of the grid t0 + k * period, in order.
    k = run.t_s / PERIOD_S
    assert np.allclose(k, np.round(k), atol=1e-3)
    assert np.all(np.diff(np.round(k)) >= 1)
    assert report["faults"] == []


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_command_stays_within_the_limits(scenario_run: Callable[[str], Run], name: str) -> None:
    run = scenario_run(name)
    assert np.all(np.isfinite(run.cmd)) and np.all(np.isfinite(run.target))
    check = check_limits(run.cmd, load_profile(), PERIOD_S)
    assert check.ok, check.violations
    profile = load_profile()
    assert np.all(run.target >= profile.position_min_rad - 1e-9)
    assert np.all(run.target <= profile.position_max_rad + 1e-9)


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_packet_sent_is_accounted_for(scenario_run: Callable[[str], Run], name: str) -> None:
    run = scenario_run(name)
    p = run.report["packets"]
    assert run.summary["completed"] is True
    assert p["received"] == (
        p["applied"] + p["superseded"] + p["stale"] + p["ignored"] + p["rejected"]
    )
    # Each count the peer expects equals the client's (the peer's --check exited 0 on it).
    assert p["received"] == run.summary["packets_sent"]
    assert p["partial_bytes_dropped"] == run.summary["partial_bytes_sent"]
    assert run.report["link"]["connects"] == run.summary["connections"]
    assert {k: reported_value(run.report, k) for k in run.summary["expected"]} == run.summary[
        "expected"
    ]
    # The newest packet the peer sent is the last target the client applied.
    last = run.summary["last_accepted"]
    assert int(run.seq[-1]) == last["seq"]
    assert np.allclose(run.target[-1], last["values"], atol=CSV_ROUNDING_RAD)


# -- one scenario each ---------------------------------------------------------------------------
def test_nan_and_inf_are_rejected_and_the_link_stays_up(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("nan-inf")
    sent = run.summary["sent"]
    p = run.report["packets"]
    assert p["rejected_non_finite"] == sent["nan"] + sent["inf"] == 7
    assert run.report["link"]["connects"] == 1
    assert run.report["link"]["disconnects"] == 0
    # No rejected packet was applied: the seqs the CSV shows are only those of valid packets.
    rejected = {s["seq_first"] for s in run.summary["steps"] if s["kind"] in ("nan", "inf")}
    assert not any(_applied_at(run, seq) for seq in rejected)


def test_a_bad_mode_byte_drops_the_link_and_the_client_reconnects(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("bad-mode")
    assert run.report["packets"]["rejected_bad_mode"] == 2
    assert run.report["link"]["connects"] == 3
    assert run.report["link"]["disconnects"] == 2
    assert len(run.event_ticks("link_loss")) == 2
    # Targets flow again after each reconnect: the last step's packets are applied.
    last_step = run.summary["steps"][-1]
    assert run.seq[-1] == last_step["seq_last"]


def test_stale_packets_are_not_applied(scenario_run: Callable[[str], Run]) -> None:
    run = scenario_run("seq-faults")
    assert run.report["packets"]["stale"] == 4
    # The applied seq never goes back: no packet older than the target became the target.
    assert np.all(np.diff(run.seq) >= 0)


def test_seq_gaps_are_counted(scenario_run: Callable[[str], Run]) -> None:
    run = scenario_run("seq-faults")
    assert run.report["packets"]["seq_gaps"] == 2
    # The jump of 100 shows in the applied seqs (a stall of the loop takes a few packets in a
    # tick, far fewer than 100 at 500 packets a second).
    assert np.count_nonzero(np.diff(run.seq) >= 100) == 1


def test_a_packet_byte_by_byte_and_a_late_half_packet_are_applied(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("fragmentation")
    steps = run.summary["steps"]
    byte_by_byte = next(s for s in steps if s["kind"] == "byte_by_byte")
    completed = next(s for s in steps if s["kind"] == "partial_then_silence" and s["packets"])
    assert _applied_at(run, byte_by_byte["seq_first"])
    assert _applied_at(run, completed["seq_first"])
    # The half packet then closed: its bytes dropped, the link reconnected.
    assert run.report["packets"]["partial_bytes_dropped"] == PACKET_SIZE // 2
    assert run.report["packets"]["overflow_bytes_dropped"] == 0  # a tick's read never overflows
    assert run.report["link"]["connects"] == 2
    # 0.4 s without a whole packet: the watchdog held meanwhile.
    assert run.report["link"]["watchdog_holds"] >= 2


def test_a_burst_is_drained_in_bounded_ticks_and_the_newest_wins(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("burst")
    bursts = run.summary["bursts"]
    assert [b["count"] for b in bursts] == [5000, 5000]
    step = np.diff(run.seq)
    # Bounded work per tick: no tick took more packets than the link's read bound.
    assert int(step.max()) <= PACKETS_PER_TICK_BOUND
    for burst in bursts:
        inside = (run.seq[1:] > burst["seq_first"]) & (run.seq[1:] <= burst["seq_last"])
        # Spread over several ticks, as the bound requires.
        assert np.count_nonzero(inside) >= -(-burst["count"] // PACKETS_PER_TICK_BOUND)
    # The newest packet wins: the last target is the last burst's last packet.
    assert int(run.seq[-1]) == bursts[-1]["seq_last"]
    assert np.allclose(run.target[-1], run.summary["last_accepted"]["values"], atol=1e-8)
    assert run.report["packets"]["superseded"] >= 2 * 5000 - 2 * 2 * PACKETS_PER_TICK_BOUND


def test_silence_stops_the_robot_smoothly_and_it_resumes_without_a_jump(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("silence")
    holds = run.event_ticks("watchdog_hold")
    assert run.report["link"]["watchdog_holds"] == len(holds) >= 2  # the gap and the end
    assert run.report["link"]["connects"] == 1
    first_hold = holds[0]
    resume = _next_applied_tick(run, first_hold)
    assert resume < len(run.seq), "targets never came back after the silence"
    # Stopped before the targets came back, then moving again.
    assert _rest_between(run, first_hold, resume)
    assert np.abs(run.velocity_rad_s[resume:]).max() > 0.01
    # No jump at the resume (the limits test checks the whole run by finite differences).
    profile = load_profile()
    step = np.abs(run.cmd[resume] - run.cmd[resume - 1])
    assert np.all(step <= profile.max_velocity_rad_s * PERIOD_S * (1 + 1e-3))


def test_a_lost_link_holds_then_reconnects_and_resumes(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("link-loss")
    assert run.report["link"]["connects"] == 3
    assert run.report["link"]["disconnects"] == 2
    losses = run.event_ticks("link_loss")
    holds = run.event_ticks("watchdog_hold")
    assert len(losses) == 2
    # The hold starts at the tick the link is lost, not a stale timeout later.
    assert all(tick in holds for tick in losses)
    assert run.seq[-1] == run.summary["steps"][-1]["seq_last"]


def test_a_listener_that_goes_away_stops_the_robot_until_it_is_back(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("listener-down")
    assert run.report["link"]["connects"] == 2
    loss = run.event_ticks("link_loss")[0]
    resume = _next_applied_tick(run, loss)
    assert resume < len(run.seq)
    assert _rest_between(run, loss, resume)
    assert run.seq[-1] == run.summary["steps"][-1]["seq_last"]


def test_a_post_mortem_keeps_the_last_ticks_of_each_event(
    scenario_run: Callable[[str], Run],
) -> None:
    run = scenario_run("link-loss")
    post_mortems = run.report["post_mortem"]
    kinds = {pm["kind"] for pm in post_mortems}
    assert {"link_loss", "watchdog_hold"} <= kinds
    for pm in post_mortems:
        assert pm["columns"] == list(CSV_COLUMNS)
        rows = np.array(pm["rows"], dtype=np.float64)
        assert len(rows) == min(POST_MORTEM_TICKS, pm["tick"] + 1)
        # The rows are the CSV's, ending at the event's tick.
        tick = pm["tick"]
        assert np.allclose(rows[-1, 0], run.t_s[tick], atol=1e-6)
        assert np.allclose(rows[:, 2:8], run.target[tick + 1 - len(rows) : tick + 1], atol=1e-8)


def test_every_fault_in_one_run(scenario_run: Callable[[str], Run]) -> None:
    run = scenario_run("everything")
    sent = run.summary["sent"]
    p = run.report["packets"]
    assert p["rejected_non_finite"] == sent["nan"] + sent["inf"]
    assert p["rejected_bad_mode"] == sent["bad_mode"]
    assert p["stale"] == sent["seq_backwards"]
    # Reconnects after the half packet, the bad mode byte, the close and the listener down.
    assert run.report["link"]["connects"] == 5
    assert run.report["link"]["watchdog_holds"] >= 4
