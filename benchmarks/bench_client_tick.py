"""The client's tick, before and after its restructuring, against a bare reference: one process,
the same minutes, variants interleaved in blocks (A/B/C/A/B/C ...).

Variants (each block builds its own link, target stage, Ruckig and pybullet, connects to the same
local ``teleop-server --source synthetic``, then runs ``--block-ticks`` releases):

- ``before``: the tick as it was before issue 9 (``benchmarks/legacy_tick.py``, a frozen copy,
  with its 100 us spin);
- ``after``: the product's ``ControlLoop`` without its dry tick;
- ``warm``: the product's ``ControlLoop`` as ``c5g-client`` builds it (the composition root's,
  ``lpc.assemble``, with the dry tick of ``lpc.warm`` in the timer's 200 us spin);
- ``bare``: Ruckig + pybullet in a plain loop on the same timer (a new target every 15 ticks, the
  synthetic operator's 30 Hz): what the two libraries cost at this period with no LPC around them.

Per variant, over its blocks, µs p50/p99/max: wake-up latency, execution (the tick's deadline
work), the LPC's own work (link, target, interpolator) and the robot simulation (pybullet, the
stand-in for the controller and the arm); misses (and why), skipped releases; per-block ratios to
the ``before`` block of the same round; each round's steal time and load average.

    python benchmarks/bench_client_tick.py [--quick] [--period-ms 2] [--block-ticks N]
        [--rounds N] [--variants before after warm bare] [--spin-us US] [--mode joints|ik]
        [--no-realtime] [--cpu N]

A variant may be given its own timer spin: ``after:100``.

Targets (issues 9 and 20): execution p99 <= 100 us and max <= 500 us at 2 ms; at 0.4 ms, 10^5
ticks with at most 0.1 % deadline misses (``--period-ms 0.4 --variants warm before --block-ticks
100000 --rounds 1``). Figures are printed, never asserted.

``--pair [--pair-periods-ms 2 0.4] [--pair-ticks N] [--pair-against DIR]`` runs the real pair
instead (``benchmarks/client_pair.py``): ``c5g-client`` and ``teleop-server`` as two processes,
the figures from the client's own report, 10^4 ticks at 2 ms and 10^5 at 0.4 ms by default.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from benchmarks import client_pair  # noqa: E402
from benchmarks.legacy_tick import LEGACY_SPIN_NS, LegacyLoop, LegacySettings  # noqa: E402
from c5g_client.config import ClientConfig  # noqa: E402
from c5g_client.kit import ComauKit  # noqa: E402
from c5g_client.profile import RobotProfile, load_profile  # noqa: E402
from lpc.assembly import Assembled, assemble  # noqa: E402
from lpc.link import Link  # noqa: E402
from lpc.realtime import RealtimeSettings, realtime_session  # noqa: E402
from lpc.stats import percentiles_us  # noqa: E402
from lpc.timer import DEFAULT_SPIN_NS  # noqa: E402
from measurement.analysis.steal import cpu_times, steal_percent  # noqa: E402

VARIANTS = ("before", "after", "warm", "bare")
STALE_TIMEOUT_NS = 200_000_000
CONNECT_TIMEOUT_S = 10.0
BARE_TARGET_EVERY_TICKS = 15
KEYS = ("p50", "p99", "max")
FIGURES = ("wake", "exec", "lpc", "sim")
EXEC_P99_TARGET_US = 100.0
EXEC_MAX_TARGET_US = 500.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Block:
    """One block's per-tick times (ns) and counts."""

    variant: str
    wake_ns: np.ndarray
    exec_ns: np.ndarray
    lpc_ns: np.ndarray
    sim_ns: np.ndarray
    misses: int
    skipped: int
    part_ns: np.ndarray | None = None
    """(ticks, 4) decode, ik, interp, sim: the loop's own parts, where it records them."""

    def figure(self, name: str) -> np.ndarray:
        """One of `FIGURES`' per-tick times (ns)."""
        return np.asarray(getattr(self, f"{name}_ns"))


@dataclass(slots=True, kw_only=True)
class Parts:
    """One block's parts: the loop the composition root built for the block's configuration,
    its link connected."""

    profile: RobotProfile
    period_ns: int
    config: ClientConfig
    kit: ComauKit
    assembled: Assembled[Any, Any]

    @property
    def link(self) -> Link:
        link = self.assembled.parts.link
        assert isinstance(link, Link)
        return link


def _connected_parts(
    profile: RobotProfile, period_ns: int, port: int, spin_ns: int | None = None
) -> Parts:
    config = ClientConfig(
        port=port,
        period_ms=period_ns / 1e6,
        stale_timeout_ms=STALE_TIMEOUT_NS / 1e6,
        spin_us=(DEFAULT_SPIN_NS if spin_ns is None else spin_ns) / 1000,
    )
    kit = ComauKit.from_config(config, profile=profile)
    assembled = assemble(config, kit)
    parts = Parts(profile=profile, period_ns=period_ns, config=config, kit=kit, assembled=assembled)
    link = parts.link
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while not link.connected:
        if time.monotonic() > deadline:
            assembled.close()
            raise RuntimeError(f"no connection to the server on port {port}")
        link.poll(time.monotonic_ns())
        time.sleep(0.001)
    return parts


def _from_record(variant: str, record: Any, rows: int, misses: int, skipped: int) -> Block:
    """A block from a recorder's arrays (release, start, end, and the parts decode, ik, interp,
    sim in that order), the first `rows` of them."""
    parts = np.asarray(record.part_ns[:rows])
    return Block(
        variant=variant,
        wake_ns=record.start_ns[:rows] - record.release_ns[:rows],
        exec_ns=record.end_ns[:rows] - record.start_ns[:rows],
        lpc_ns=parts[:, :3].sum(axis=1),
        sim_ns=parts[:, 3].copy(),
        misses=misses,
        skipped=skipped,
        part_ns=parts.copy(),
    )


def run_before(p: Parts, ticks: int) -> Block:
    """The frozen copy of the old tick on the parts the root built (its timer, link, stage,
    interpolator and robot)."""
    parts = p.assembled.parts
    timer = parts.timer
    loop = LegacyLoop(
        settings=LegacySettings(
            period_ns=p.period_ns,
            stale_timeout_ns=STALE_TIMEOUT_NS,
            duration_ns=ticks * p.period_ns,
        ),
        clock=timer.clock, timer=timer, link=p.link, stage=parts.stage,
        interpolator=parts.interpolator, sim=parts.sim, capacity_ticks=ticks + 2,
    )  # fmt: skip
    loop.run()
    r = loop.recorder
    return _from_record("before", r, r.stored, loop.deadline_misses, timer.skipped_releases)


def run_after(p: Parts, ticks: int, *, warm: bool = False, name: str = "after") -> Block:
    """The product's loop, from the root, on the block's link, stage, interpolator and robot:
    with its dry tick (``warm``) or without."""
    config = p.config.model_copy(update={"duration_s": ticks * p.period_ns / 1e9})
    built = p.assembled.parts
    loop = assemble(
        config, p.kit, link=built.link, sim=built.sim, stage=built.stage,
        interpolator=built.interpolator, dry_tick=warm,
    ).loop  # fmt: skip
    loop.run()
    log = loop.recorder.log()
    return _from_record(name, log, len(log), loop.deadline_misses, loop.deadlines.skipped_releases)


def run_bare(p: Parts, ticks: int) -> Block:
    """Ruckig and pybullet only, on the same timer: the floor under any tick."""
    home = p.profile.home_rad
    targets = [home + 0.2 * np.sin(np.arange(6) + k) for k in range(16)]
    built = p.assembled.parts
    interp, sim, timer = built.interpolator, built.sim, built.timer
    now = timer.clock.now_ns
    out = np.zeros(6)
    interp.reset(home.copy())
    times = np.zeros((ticks, 4), dtype=np.int64)
    timer.start(now() + p.period_ns)
    for k in range(ticks):
        release = timer.wait()
        start = now()
        if k % BARE_TARGET_EVERY_TICKS == 0:
            interp.set_target(targets[(k // BARE_TARGET_EVERY_TICKS) % 16])
        interp.step()
        t_interp = now()
        sim.command(interp.position)
        sim.step()
        sim.read_positions(out)
        end = now()
        row = times[k]
        row[0], row[1], row[2], row[3] = release, start, t_interp, end
    release_ns, start_ns, t_interp_ns, end_ns = times.T
    return Block(
        variant="bare",
        wake_ns=start_ns - release_ns,
        exec_ns=end_ns - start_ns,
        lpc_ns=t_interp_ns - start_ns,
        sim_ns=end_ns - t_interp_ns,
        misses=int(np.count_nonzero(end_ns > release_ns + p.period_ns)),
        skipped=timer.skipped_releases,
    )


RUNNERS: dict[str, Callable[[Parts, int], Block]] = {
    "before": run_before,
    "after": run_after,
    "warm": lambda p, ticks: run_after(p, ticks, warm=True, name="warm"),
    "bare": run_bare,
}


def _print_pooled(blocks: list[Block], variants: Sequence[str], period_ns: int) -> None:
    head = "".join(f"{f + ' ' + k:>9s}" for f in FIGURES for k in KEYS)
    print(f"{'variant':<8s}{'ticks':>8s}{'misses':>8s}{'skipped':>8s}{head}")
    for v in variants:
        mine = [b for b in blocks if b.variant == v]
        if not mine:
            continue
        cells = ""
        for f in FIGURES:
            figures = percentiles_us(np.concatenate([b.figure(f) for b in mine]))
            cells += "".join(f"{figures[k]:>9.1f}" for k in KEYS)
        ticks = sum(len(b.exec_ns) for b in mine)
        misses = sum(b.misses for b in mine)
        skipped = sum(b.skipped for b in mine)
        print(f"{v:<8s}{ticks:>8d}{misses:>8d}{skipped:>8d}{cells}")
        if v in ("after", "warm"):
            exec_us = percentiles_us(np.concatenate([b.exec_ns for b in mine]))
            met = exec_us["p99"] <= EXEC_P99_TARGET_US and exec_us["max"] <= EXEC_MAX_TARGET_US
            share = 100.0 * misses / max(1, ticks + skipped)
            print(
                f"  {v}: execution target (p99 <= {EXEC_P99_TARGET_US:g}, max <= "
                f"{EXEC_MAX_TARGET_US:g} us) {'met' if met else 'NOT met'}; "
                f"misses {share:.3f} % of {ticks + skipped} releases at {period_ns / 1e6:g} ms"
            )
        print("  " + _miss_causes(mine, period_ns))


def _miss_causes(blocks: list[Block], period_ns: int) -> str:
    """Why ticks missed: their own execution took more than half a period, or they started more
    than half a period late (a stall of the machine, or the slack work of the tick before)."""
    wake = np.concatenate([b.wake_ns for b in blocks])
    exec_ns = np.concatenate([b.exec_ns for b in blocks])
    missed = wake + exec_ns > period_ns
    long_exec = int(np.count_nonzero(missed & (exec_ns > period_ns // 2)))
    late = int(np.count_nonzero(missed & (wake > period_ns // 2)))
    stalls = int(np.count_nonzero(wake > 10 * period_ns))
    return (
        f"misses: {int(np.count_nonzero(missed))}, of which execution > period/2: {long_exec}, "
        f"started > period/2 late: {late}; starts > 10 periods late (stalls): {stalls}"
    )


def _print_parts(blocks: list[Block], variants: Sequence[str]) -> None:
    """Each recorded part of the tick, pooled, for the variants that record them."""
    names = ("decode", "ik", "interp", "sim")
    print("parts, us:" + "".join(f"{n + ' ' + k:>11s}" for n in names for k in KEYS))
    for v in variants:
        mine = [b.part_ns for b in blocks if b.variant == v and b.part_ns is not None]
        if not mine:
            continue
        parts = np.concatenate(mine)
        cells = ""
        for i in range(len(names)):
            figures = percentiles_us(parts[:, i])
            cells += "".join(f"{figures[k]:>11.1f}" for k in KEYS)
        print(f"{v:<10s}{cells}")


def _print_ratios(rounds: list[list[Block]], variants: Sequence[str]) -> None:
    """Per round, each variant's p50 and p99 over the ``before`` block of the same round."""
    others = [v for v in variants if v != "before"]
    if "before" not in variants or not others:
        return
    print("ratios to `before` of the same round (median over rounds), exec and lpc:")
    for v in others:
        cells = []
        for f in ("exec", "lpc"):
            for k in ("p50", "p99"):
                ratios = []
                for blocks in rounds:
                    by = {b.variant: b for b in blocks}
                    base = percentiles_us(by["before"].figure(f))[k]
                    ratios.append(percentiles_us(by[v].figure(f))[k] / base if base else 0.0)
                cells.append(f"{f} {k} {float(np.median(ratios)):.2f}x")
        print(f"  {v:<8s}" + "  ".join(cells))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_client_tick", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="1000 ticks a block, 2 rounds")
    parser.add_argument("--period-ms", type=float, default=2.0)
    parser.add_argument("--block-ticks", type=int, default=None, metavar="N")
    parser.add_argument("--rounds", type=int, default=None, metavar="N")
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), metavar="NAME[:SPIN_US]",
                        help=f"of {', '.join(VARIANTS)}; :SPIN_US: its timer spin")  # fmt: skip
    parser.add_argument("--spin-us", type=float, default=None, help="the timer's spin margin")
    parser.add_argument("--mode", default="joints", choices=["joints", "ik"])
    parser.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--cpu", type=int, default=None, help="the client's CPU (the last)")
    parser.add_argument("--pair", action="store_true", help="the real pair instead (two processes)")
    parser.add_argument("--pair-periods-ms", type=float, nargs="+", default=[2.0, 0.4])
    parser.add_argument("--pair-ticks", type=int, default=None, metavar="N")
    parser.add_argument("--pair-against", type=Path, default=None, metavar="DIR",
                        help="also run the client of this source tree, in turn")  # fmt: skip
    args = parser.parse_args(argv)
    if args.pair:
        return client_pair.main(args)
    unknown = [v for v in args.variants if v.partition(":")[0] not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown}; choose from {', '.join(VARIANTS)}")
    block_ticks = args.block_ticks or (1000 if args.quick else 2500)
    rounds = args.rounds or (2 if args.quick else 4)
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    period_ns = round(args.period_ms * 1e6)
    spin_ns = None if args.spin_us is None else round(args.spin_us * 1000)
    profile = load_profile()
    print(
        f"# bench_client_tick: period {args.period_ms:g} ms, {rounds} rounds of "
        f"{block_ticks} ticks per variant, {args.mode} packets, client CPU {cpu}, "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    server, port = client_pair.start_server(cpu, args.mode)
    all_rounds: list[list[Block]] = []
    n = len(args.variants)
    try:
        rt = RealtimeSettings(realtime=args.realtime, cpu=cpu)
        with realtime_session(rt) as sched:
            print(f"# scheduling {sched.policy} {sched.priority}, mlockall {sched.mlockall}, "
                  f"cpu {sched.cpu_affinity}; {'; '.join(sched.notes) or 'complete'}")  # fmt: skip
            for r in range(rounds):
                before = cpu_times()
                blocks = []
                # Each round starts one variant later: no variant always runs first.
                for v in args.variants[r % n :] + args.variants[: r % n]:
                    name, _, spin_us = v.partition(":")
                    own_spin_ns = round(float(spin_us) * 1000) if spin_us else spin_ns
                    if name == "before" and own_spin_ns is None:
                        own_spin_ns = LEGACY_SPIN_NS  # its timer's spin, as it was
                    parts = _connected_parts(profile, period_ns, port, own_spin_ns)
                    try:
                        block = RUNNERS[name](parts, block_ticks)
                        blocks.append(dataclasses.replace(block, variant=v))
                    finally:
                        parts.assembled.close()
                steal = steal_percent(before, cpu_times())
                shown = ", ".join(f"{c} {s:.1f} %" for c, s in sorted(steal.items()))
                p99s = "  ".join(
                    f"{b.variant} exec p99 {percentiles_us(b.exec_ns)['p99']:.1f}" for b in blocks
                )
                print(f"round {r + 1}: steal {shown or 'n/a'}; load {os.getloadavg()[0]:.2f}; "
                      f"{p99s}")  # fmt: skip
                all_rounds.append(blocks)
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    blocks = [b for rnd in all_rounds for b in rnd]
    print("pooled, us (wake = start - release; exec = the tick's deadline-relevant work;")
    print("lpc = link + target + interpolator; sim = pybullet, the controller and arm stand-in):")
    _print_pooled(blocks, args.variants, period_ns)
    _print_parts(blocks, args.variants)
    _print_ratios(all_rounds, args.variants)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
