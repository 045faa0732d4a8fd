"""`c5g-compare-interpolators`: one recorded target stream through stop-and-go, PID and Ruckig
(thesis 4.2.4), offline and deterministic.

    c5g-compare-interpolators [--source SPEC ...] [--duration S] [--json FILE] [--plot FILE.png]

The target stream is what the server would send: each frame of the source through the server's
`TargetPipeline` (joints mode: retargeting and the moving-average filter), at the frame's
recorded time. The client side is replayed tick by tick at the client's period with its own
parts: the newest target that has arrived by a tick is applied at that tick (older ones in the
same tick are superseded), clamped by the client's limits policy, handed to the interpolator
(``make_interpolator``) at once, then one ``step``. No sockets and no clock: the same input
gives the same table on any machine (the live pair is what ``teleop-demo`` measures). The robot
starts at the first target, so the figures are about following the motion, not the approach.

Per interpolator: RMS and max tracking error of the command against the target in force (worst
joint, degrees), the lag (the delay that best aligns command and target), the time to settle
within `SETTLE_TOLERANCE_DEG` of the last target after it arrived, the peak velocity,
acceleration and jerk of the command (finite differences) as a fraction of the profile's limits,
the limit violations (samples, any joint, beyond the limits policy's tolerance), and the stops
(standstills while still away from the target: how often the robot stopped before moving on).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from c5g_client.interpolators import make_interpolator
from c5g_client.limits import DEFAULT_RELATIVE_TOLERANCE, JointLimits
from c5g_client.profile import RobotProfile, load_profile
from measurement.errors import MeasurementError
from measurement.target_stream import (
    SYNTHETIC_DEFAULT_S,
    TargetStream,
    TickTargets,
    build_target_stream,
    tick_targets,
)
from measurement.tracking import best_lag_ticks, tracking_error
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.parser import ArgumentParser

__all__ = [
    "InterpolatorResult",
    "SourceStudy",
    "TargetStream",
    "TickTargets",
    "build_target_stream",
    "evaluate",
    "main",
    "markdown_table",
    "run_interpolator",
    "study",
    "tick_targets",
]

FloatArray = npt.NDArray[np.float64]
DEFAULT_PERIOD_S = 0.002
STUDY_ORDER = ("stop-and-go", "pid", "ruckig")
SETTLE_TOLERANCE_DEG = 0.1
"""Settled: every joint within this of the last target (a tenth of a degree: well below what an
operator can see, well above round-off)."""
SETTLE_RUN_S = 10.0
STANDSTILL_RAD_S = 1e-3
"""Below this speed on every joint (0.06 °/s) the commanded robot stands still."""
"""Ticks run after the last target arrived, to measure the settling (all of them settle sooner)."""
MAX_LAG_S = 3.0
"""The longest lag searched (a stop-and-go robot at 30 Hz targets can trail by seconds)."""
FOLLOW_RATIO = 0.8
"""A lag is reported only if shifting the command by it removes at least a fifth of the RMS
error; otherwise the command does not follow the target and no delay describes it."""


@dataclass(frozen=True, slots=True, kw_only=True)
class InterpolatorResult:
    """One row of the study's table."""

    source: str
    interpolator: str
    rms_error_deg: float
    max_error_deg: float
    lag_s: float | None
    """None: no delay describes the command: the best alignment is at the edge of the search
    (`MAX_LAG_S`), or it leaves more than `FOLLOW_RATIO` of the RMS error."""
    aligned_rms_deg: float
    """RMS error once the command is shifted back by the lag: what the lag does not explain (a
    command that does not follow the target keeps a large one)."""
    settle_s: float | None
    """None: not settled within `SETTLE_RUN_S`."""
    peak_velocity_ratio: float
    peak_acceleration_ratio: float
    peak_jerk_ratio: float | None
    """None for an acceleration-limited profile (infinite jerk limit)."""
    violations: dict[str, int]
    stops: int
    """Times the command came to a standstill while still away from the target in force (the
    stop-and-go robot's stops before each new move)."""

    def as_dict(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "interpolator": self.interpolator,
            "rms_error_deg": self.rms_error_deg,
            "max_error_deg": self.max_error_deg,
            "lag_s": self.lag_s,
            "aligned_rms_error_deg": self.aligned_rms_deg,
            "settle_s": self.settle_s,
            "peak_velocity_ratio": self.peak_velocity_ratio,
            "peak_acceleration_ratio": self.peak_acceleration_ratio,
            "peak_jerk_ratio": self.peak_jerk_ratio,
            "violations": dict(self.violations),
            "stops": self.stops,
        }


def run_interpolator(
    name: str, limits: JointLimits, period_s: float, ticks: TickTargets
) -> FloatArray:
    """The commanded positions, one row per tick, as the client's loop makes them."""
    interp = make_interpolator(name, limits, period_s)
    interp.reset(ticks.target[0].copy())
    target, new = ticks.target, ticks.new
    cmd = np.empty_like(target)
    for k in range(target.shape[0]):
        if new[k]:
            interp.set_target(target[k])
        interp.step()
        cmd[k] = interp.position
    return cmd


def _ratio(peaks: FloatArray, bounds: FloatArray) -> float:
    return float(np.max(peaks / bounds))


def _count_over(series: FloatArray, bounds: FloatArray) -> int:
    return int(np.count_nonzero(np.abs(series) > bounds * (1.0 + DEFAULT_RELATIVE_TOLERANCE)))


def evaluate(
    source: str,
    name: str,
    cmd: FloatArray,
    ticks: TickTargets,
    profile: RobotProfile,
    period_s: float,
) -> InterpolatorResult:
    """The table row of one interpolator's commands against the ticks' targets."""
    end = ticks.last_arrival_tick + 1
    error = tracking_error(cmd[:end], ticks.target[:end])
    max_lag = min(round(MAX_LAG_S / period_s), end // 2)  # best_lag_ticks searches no further
    lag = best_lag_ticks(cmd[:end], ticks.target[:end], max_lag)
    aligned = tracking_error(cmd[lag:end], ticks.target[: end - lag])
    follows = lag < max_lag and aligned.worst_rms_deg <= FOLLOW_RATIO * error.worst_rms_deg
    final = ticks.target[-1]
    off = np.max(np.abs(cmd - final), axis=1) > math.radians(SETTLE_TOLERANCE_DEG)
    off[: ticks.last_arrival_tick] = True
    unsettled = np.flatnonzero(off)
    settle: float | None = None
    if unsettled[-1] < off.shape[0] - 1:
        settle = (int(unsettled[-1]) + 1 - ticks.last_arrival_tick) * period_s
    velocity = np.diff(cmd, axis=0) / period_s
    still = np.max(np.abs(velocity[: end - 1]), axis=1) < STANDSTILL_RAD_S
    away = np.max(np.abs(cmd[1:end] - ticks.target[1:end]), axis=1) > math.radians(
        SETTLE_TOLERANCE_DEG
    )
    stops = int(np.count_nonzero(still[1:] & ~still[:-1] & away[1:]))
    acceleration = np.diff(velocity, axis=0) / period_s
    jerk = np.diff(acceleration, axis=0) / period_s
    jerk_bound = profile.max_jerk_rad_s3
    finite_jerk = bool(np.all(np.isfinite(jerk_bound)))
    lower, upper = profile.position_min_rad, profile.position_max_rad
    violations = {
        "position": int(np.count_nonzero((cmd < lower - 1e-9) | (cmd > upper + 1e-9))),
        "velocity": _count_over(velocity, profile.max_velocity_rad_s),
        "acceleration": _count_over(acceleration, profile.max_acceleration_rad_s2),
        "jerk": _count_over(jerk, jerk_bound) if finite_jerk else 0,
    }
    return InterpolatorResult(
        source=source,
        interpolator=name,
        rms_error_deg=error.worst_rms_deg,
        max_error_deg=error.worst_max_deg,
        lag_s=lag * period_s if follows else None,
        aligned_rms_deg=aligned.worst_rms_deg,
        settle_s=settle,
        peak_velocity_ratio=_ratio(np.abs(velocity).max(axis=0), profile.max_velocity_rad_s),
        peak_acceleration_ratio=_ratio(
            np.abs(acceleration).max(axis=0), profile.max_acceleration_rad_s2
        ),
        peak_jerk_ratio=_ratio(np.abs(jerk).max(axis=0), jerk_bound) if finite_jerk else None,
        violations=violations,
        stops=stops,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class SourceStudy:
    """The study of one source: the rows and the signals to plot."""

    stream: TargetStream
    ticks: TickTargets
    commands: dict[str, FloatArray]
    results: tuple[InterpolatorResult, ...]


def study(
    spec: str,
    *,
    duration_s: float | None = None,
    profile: RobotProfile | None = None,
    period_s: float = DEFAULT_PERIOD_S,
    interpolators: Sequence[str] = STUDY_ORDER,
) -> SourceStudy:
    """The three interpolators on one source."""
    profile = profile or load_profile()
    stream = build_target_stream(spec, duration_s=duration_s)
    ticks = tick_targets(stream, profile, period_s, extra_ticks=round(SETTLE_RUN_S / period_s))
    commands = {name: run_interpolator(name, profile, period_s, ticks) for name in interpolators}
    results = tuple(
        evaluate(stream.name, name, cmd, ticks, profile, period_s) for name, cmd in commands.items()
    )
    return SourceStudy(stream=stream, ticks=ticks, commands=commands, results=results)


def _fmt(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def markdown_table(results: Sequence[InterpolatorResult]) -> str:
    """The rows as a markdown table."""
    header = (
        "| source | interpolator | RMS err (deg) | max err (deg) | lag (ms) | RMS at lag (deg) "
        "| settle (s) "
        "| peak v/vmax | peak a/amax | peak j/jmax | violations (v/a/j) | stops |"
    )
    separator = "|" + "---|" * (header.count("|") - 1)
    lines = [header, separator]
    for r in results:
        v = r.violations
        lag = "n/a" if r.lag_s is None else f"{r.lag_s * 1e3:.0f}"
        lines.append(
            f"| {r.source} | {r.interpolator} | {r.rms_error_deg:.2f} | {r.max_error_deg:.2f} "
            f"| {lag} | {r.aligned_rms_deg:.2f} | {_fmt(r.settle_s, '.2f')} "
            f"| {r.peak_velocity_ratio:.2f} "
            f"| {r.peak_acceleration_ratio:.2f} | {_fmt(r.peak_jerk_ratio, '.2f')} "
            f"| {v['velocity'] + v['position']}/{v['acceleration']}/{v['jerk']} | {r.stops} |"
        )
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="c5g-compare-interpolators",
        description="The same recorded target stream through stop-and-go, PID and Ruckig, "
        "offline at the client's period: tracking error, lag, settling, peaks, violations.",
    )
    p.add_argument("--source", action="append", default=None, metavar="SPEC",
                   help="synthetic, FILE.jsonl or FILE.bvh; repeatable "
                   "(default: the bundled motion capture and the synthetic operator)")  # fmt: skip
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="seconds of each source (default: the whole recording; "
                   f"{SYNTHETIC_DEFAULT_S:g} s of the synthetic operator)")  # fmt: skip
    p.add_argument("--period-ms", type=float, default=DEFAULT_PERIOD_S * 1e3, metavar="MS",
                   help=f"client period ({DEFAULT_PERIOD_S * 1e3:g})")  # fmt: skip
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="write the rows here")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="joint 1: target and the three commands over time")  # fmt: skip
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run `c5g-compare-interpolators`; returns the exit code."""
    from teleop_server.sources import DEFAULT_BVH_PATH, SYNTHETIC_SPEC

    try:
        args = build_parser().parse_args(argv)
        if args.duration is not None and not args.duration > 0:
            raise UsageError("--duration must be positive")
        if not args.period_ms > 0:
            raise UsageError("--period-ms must be positive")
    except UsageError as exc:
        print(f"c5g-compare-interpolators: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    specs = args.source or [str(DEFAULT_BVH_PATH), SYNTHETIC_SPEC]
    period_s = args.period_ms / 1e3
    try:
        profile = load_profile()
        studies = [
            study(spec, duration_s=args.duration, profile=profile, period_s=period_s)
            for spec in specs
        ]
    except MeasurementError as exc:
        print(f"c5g-compare-interpolators: error: {exc}", file=sys.stderr)
        return 1
    rows = [r for s in studies for r in s.results]
    print(markdown_table(rows))
    if args.json is not None:
        document = {
            "period_s": period_s,
            "settle_tolerance_deg": SETTLE_TOLERANCE_DEG,
            "sources": [
                {
                    "name": s.stream.name,
                    "targets": int(s.stream.arrival_s.shape[0]),
                    "duration_s": float(s.stream.arrival_s[-1]),
                    "superseded": s.ticks.superseded,
                    "clamped": s.ticks.clamped,
                }
                for s in studies
            ],
            "rows": [r.as_dict() for r in rows],
        }
        args.json.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    if args.plot is not None:
        from measurement.plots import JointSeries, plot_interpolators

        series = [
            JointSeries(
                title=s.stream.name,
                t_s=np.arange(s.ticks.target.shape[0]) * period_s,
                target=s.ticks.target[:, 0],
                commands={name: cmd[:, 0] for name, cmd in s.commands.items()},
            )
            for s in studies
        ]
        plot_interpolators(args.plot, series, joint=1)
    return 0
