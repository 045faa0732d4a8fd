"""`c5g-compare-interpolators`: recorded target streams through the server's filters and the
client's interpolators, with and without feed-forward (thesis 4.2.4), offline and deterministic.

    c5g-compare-interpolators [--config FILE.toml] [flags that override it] [--print-config]

The flags are `StudyConfig`'s fields (`measurement.study.config`): ``[--source SPEC ...]
[--noise-mm SIGMA ...] [--filter NAME ...] [--interpolator NAME ...] [--feedforward NAME ...]
[--duration S] [--json FILE] [--plot FILE.png]`` and the server's filter parameters.

The target stream is what the server would send: each frame of the source through the server's
`TargetPipeline` (joints mode: retargeting, continuous angles and the filter of the row), at the
frame's recorded time. The client side is replayed tick by tick at the client's period with its
own parts: the newest target that has arrived by a tick is applied at that tick (older ones in the
same tick are superseded), clamped by the client's limits policy, handed to the interpolator
(with feed-forward when the row says so) at once, then one ``step``. No sockets and no clock: the
same input gives the same table on any machine (the live pair is what ``teleop-demo`` measures).
The robot starts at the first target.

Rows: one per source and combination of filter, interpolator and feed-forward (`COMBINATIONS`
by default: the thesis's settings, the two other interpolators, and the new parts one by one);
``--filter``, ``--interpolator`` or ``--feedforward`` ask for every combination of the values
given instead (feed-forward applies to Ruckig only). The synthetic operator runs once per
``--noise-mm`` (default 0 and 10 mm). ``--wrist`` is the server's (the continuous wrist by
default, ``thesis`` for eqs. 4.9-4.12). The figures of a row: `measurement.study.rows`, the
arm error among them (of the targets sent and of the command at its best delay, the wrist jumps,
joints 4 and 5's lag).
"""

from __future__ import annotations

import itertools
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from c5g_client.interpolators import INTERPOLATOR_NAMES
from c5g_client.profile import RobotProfile, load_profile
from measurement.analysis.arm_error import ArmFigures, arm_figures
from measurement.command_line import command_main
from measurement.errors import MeasurementError
from measurement.study.config import (
    DEFAULT_NOISE_MM,
    DEFAULT_PERIOD_S,
    STUDY_FEEDFORWARD,
    StudyConfig,
)
from measurement.study.rows import (
    SETTLE_TOLERANCE_DEG,
    InterpolatorResult,
    evaluate,
    run_interpolator,
)
from measurement.study.table import markdown_table
from measurement.study.target_stream import (
    TargetStream,
    TickTargets,
    build_target_stream,
    tick_targets,
)
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.output import write_stdout
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name
from teleop_server.filters.value_filter import FilterSettings

__all__ = [
    "COMBINATIONS",
    "DEFAULT_NOISE_MM",
    "Combination",
    "InterpolatorResult",
    "SourceStudy",
    "StudyConfig",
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
SETTLE_RUN_S = 10.0
"""Ticks run after the last target arrived, to measure the settling (all of them settle sooner)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Combination:
    """The server's filter and the client's interpolator and feed-forward of one row."""

    filter: str = "moving-average"
    interpolator: str = "ruckig"
    feedforward: str = "none"


THESIS = Combination()
"""The thesis's settings: eq. 4.13's moving average (n = 20), Ruckig, no feed-forward."""
COMBINATIONS = (
    Combination(interpolator="stop-and-go"),
    Combination(interpolator="pid"),
    THESIS,
    Combination(feedforward="velocity"),
    Combination(filter="none", feedforward="velocity"),
    Combination(filter="one-euro"),
    Combination(filter="one-euro", feedforward="velocity"),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class SourceStudy:
    """The study of one source: the rows and the signals to plot."""

    name: str
    operator: FloatArray
    """The operator's joints at each tick (of the first row's stream)."""
    commands: dict[str, FloatArray]
    results: tuple[InterpolatorResult, ...]
    streams: dict[str, tuple[TargetStream, TickTargets]]
    """Per filter label: the target stream and its ticks."""


def study(
    spec: str,
    *,
    duration_s: float | None = None,
    noise_mm: float = 0.0,
    profile: RobotProfile | None = None,
    period_s: float = DEFAULT_PERIOD_S,
    combinations: Sequence[Combination] = COMBINATIONS,
    filter_settings: dict[str, FilterSettings] | None = None,
    wrist: str = "continuous",
    wrist_singular_deg: float = 10.0,
) -> SourceStudy:
    """Every combination on one source (`filter_settings` gives the parameters of a filter name;
    default: each filter's defaults; `wrist` and `wrist_singular_deg` the server's wrist)."""
    profile = profile or load_profile()
    settings = filter_settings or {}
    streams: dict[str, tuple[TargetStream, TickTargets]] = {}
    commands: dict[str, FloatArray] = {}
    results = []
    extra = round(SETTLE_RUN_S / period_s)
    for combo in combinations:
        chosen = settings.get(combo.filter) or FilterSettings(kind=combo.filter)  # type: ignore[arg-type]
        label = chosen.describe(wrist=wrist == "continuous")
        if label not in streams:
            stream = build_target_stream(
                spec, duration_s=duration_s, filter=chosen, noise_mm=noise_mm, wrist=wrist,
                wrist_singular_deg=wrist_singular_deg,
            )  # fmt: skip
            streams[label] = (stream, tick_targets(stream, profile, period_s, extra_ticks=extra))
        stream, ticks = streams[label]
        sent = _arm_sent(stream, wrist_singular_deg)
        cmd = run_interpolator(
            combo.interpolator, profile, period_s, ticks, feedforward=combo.feedforward
        )
        commands[f"{combo.filter}/{combo.interpolator}/{combo.feedforward}"] = cmd
        results.append(
            evaluate(
                source=stream.name,
                filter=label,
                interpolator=combo.interpolator,
                feedforward=combo.feedforward,
                cmd=cmd,
                ticks=ticks,
                profile=profile,
                period_s=period_s,
                arm_sent=sent,
                mirror=stream.mirror,
            )
        )
    first_stream, first_ticks = next(iter(streams.values()))
    return SourceStudy(
        name=first_stream.name,
        operator=first_ticks.operator,
        commands=commands,
        results=tuple(results),
        streams=streams,
    )


def _arm_sent(stream: TargetStream, band_deg: float) -> ArmFigures | None:
    """The arm figures of the targets sent (reach and hand error, jumps), None without the
    operator's reach and hand."""
    if stream.reach is None or stream.hand is None:
        return None
    t = stream.arrival_s
    period = float(np.median(np.diff(t))) if t.shape[0] > 1 else 0.0
    return arm_figures(
        stream.values, stream.reach, stream.hand, duration_s=float(t[-1]) + period,
        band_deg=band_deg, mirror=stream.mirror,
    )  # fmt: skip


def _combinations(args: StudyConfig) -> tuple[Combination, ...]:
    if not (args.filter or args.interpolator or args.feedforward):
        return COMBINATIONS
    product = itertools.product(
        args.filter or ["moving-average", "one-euro"],
        [str(name) for name in args.interpolator] or list(INTERPOLATOR_NAMES),
        args.feedforward or list(STUDY_FEEDFORWARD),
    )
    return tuple(
        Combination(filter=f, interpolator=i, feedforward=ff)
        for f, i, ff in product
        if ff == "none" or i == "ruckig"
    )


def _filter_settings(args: StudyConfig) -> dict[str, FilterSettings]:
    return {kind: args.filter_settings(kind) for kind in ("moving-average", "one-euro")}


def _runs(specs: Sequence[str], noise: Sequence[float]) -> list[tuple[str, float]]:
    from teleop_server.sources import SYNTHETIC_SPEC

    runs: list[tuple[str, float]] = []
    for spec in specs:
        runs += [(spec, sigma) for sigma in noise] if spec == SYNTHETIC_SPEC else [(spec, 0.0)]
    return runs


def _document(studies: Sequence[SourceStudy], period_s: float) -> dict[str, Any]:
    return {
        "period_s": period_s,
        "settle_tolerance_deg": SETTLE_TOLERANCE_DEG,
        "sources": [
            {
                "name": s.name,
                "filter": label,
                "targets": int(stream.arrival_s.shape[0]),
                "duration_s": float(stream.arrival_s[-1]),
                "superseded": ticks.superseded,
                "clamped": ticks.clamped,
            }
            for s in studies
            for label, (stream, ticks) in s.streams.items()
        ],
        "rows": [r.as_dict() for s in studies for r in s.results],
    }


PROG = "c5g-compare-interpolators"
COMMAND_LINE = ModelCommandLine(
    StudyConfig,
    prog=PROG,
    description="Run recorded target streams through the server's filters and the client's "
    "interpolators, offline at the client's period, and compare them: operator-to-robot lag, "
    "tracking error, roughness, peaks, violations. Every flag is a key of the --config file.",
)


def main(argv: Sequence[str] | None = None) -> int:
    """Run `c5g-compare-interpolators`; returns the exit code."""
    return command_main(COMMAND_LINE, _run, argv)


def _run(args: StudyConfig) -> int:
    """The study of `args`; returns the exit code."""
    from teleop_server.sources import DEFAULT_BVH_PATH, SYNTHETIC_SPEC

    settings = _filter_settings(args)
    specs = args.source or [str(DEFAULT_BVH_PATH), SYNTHETIC_SPEC]
    noise = args.noise_mm
    period_s = args.period_ms / 1e3
    combinations = _combinations(args)
    runs = list(_runs(specs, noise))
    studies = []
    interrupted: KeyboardInterrupt | None = None
    # SIGINT or SIGTERM: the sources studied so far are shown.
    with interrupt_on_signals():
        try:
            profile = load_profile()
            for spec, sigma in runs:
                studies.append(
                    study(spec, duration_s=args.duration_s, noise_mm=sigma, profile=profile,
                          period_s=period_s, combinations=combinations, filter_settings=settings,
                          wrist=args.wrist, wrist_singular_deg=args.wrist_singular_deg)
                )  # fmt: skip
        except MeasurementError as exc:
            print(f"c5g-compare-interpolators: error: {exc}", file=sys.stderr)
            return 1
        except KeyboardInterrupt as exc:
            interrupted = exc
    if interrupted is not None:
        print(f"c5g-compare-interpolators: stopped by {signal_name(interrupted)} after "
              f"{len(studies)} of {len(runs)} sources", file=sys.stderr)  # fmt: skip
        if not studies:
            return interrupted_status(interrupted)
    write_stdout(markdown_table([r for s in studies for r in s.results]) + "\n")
    if args.json_path is not None:
        document = _document(studies, period_s)
        args.json_path.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    if args.plot_path is not None:
        from measurement.plots.figures import JointSeries, plot_interpolators

        series = [
            JointSeries(
                title=f"{s.name} (grey: the operator)",
                t_s=np.arange(s.operator.shape[0], dtype=np.float64) * period_s,
                target=s.operator[:, 0],
                commands={name: cmd[:, 0] for name, cmd in s.commands.items()},
            )
            for s in studies
        ]
        plot_interpolators(args.plot_path, series, joint=1)
    return 0 if interrupted is None else interrupted_status(interrupted)
