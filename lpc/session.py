"""One run of the control loop as a client process runs it, for any robot: the command line's
checks, the live status line, SIGINT/SIGTERM as a stop request, the real-time set-up and the GC
guard around `loop.run()`, the run's outcome (`lpc.outcome`), the report and the per-tick
CSV, the closing lines and the exit status. `c5g-client` (the Smart5 SiX) and `nao-client` build
their own loop (link, stage, interpolator, robot stand-in) and share this.
"""

from __future__ import annotations

import contextlib
import gc
import json
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

from c5g_client.config import LoopClientConfig
from lpc.components import FloatArray
from lpc.errors import C5GClientError, ConfigError, ProfileError
from lpc.loop import ControlLoop
from lpc.outcome import EXIT_FAILED, EXIT_OK, RunEnding, Verdict, classify
from lpc.realtime import realtime_session
from lpc.report import RunSummary, check_writable, write_report, write_trajectory
from lpc.status import StatusLine
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine, Parsed
from teleop_cli.output import write_stdout
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name

__all__ = [
    "LoopRun",
    "client_main",
    "finish_run",
    "parse_checked",
    "realtime_line",
    "run_loop",
]

ConfigT = TypeVar("ConfigT", bound=LoopClientConfig)


def parse_checked(
    command_line: ModelCommandLine[ConfigT], argv: Sequence[str] | None
) -> Parsed[ConfigT]:
    """The parsed command line; the report and CSV paths are checked now, before a run starts,
    so that a run is never lost to a path that cannot be written at its end."""
    parsed = command_line.parse(argv)
    if not parsed.print_config:
        config = parsed.config
        for path, flag in (
            (config.report_path, "--report"),
            (config.trajectory_path, "--trajectory"),
        ):
            if path is not None:
                check_writable(path, flag)
    return parsed


@contextlib.contextmanager
def _gc_off() -> Iterator[None]:
    """The GC frozen and disabled for the run even without the real-time set-up."""
    was_enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if was_enabled:
            gc.enable()


class _SignalStop:
    """SIGINT and SIGTERM set the loop's stop flag (the loop ends its tick and reports); which
    signal it was is kept for the closing line."""

    def __init__(self, stop: Callable[[], None]) -> None:
        self._stop = stop
        self.signal_name: str | None = None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.signal_name = signal.Signals(signum).name
        self._stop()

    @contextlib.contextmanager
    def installed(self) -> Iterator[None]:
        sigs = (signal.SIGINT, signal.SIGTERM)
        previous = {sig: signal.signal(sig, self._handler) for sig in sigs}
        try:
            yield
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)


def realtime_line(
    notes: Sequence[str], scheduling: dict[str, object], prog: str = "c5g-client"
) -> str:
    """The one line that says what the real-time set-up did not get, and what the run has."""
    missing = "; ".join(note.replace(": ", " (", 1) + ")" if ": " in note else note
                        for note in notes)  # fmt: skip
    have = [str(scheduling.get("policy"))]
    if scheduling.get("policy") == "SCHED_FIFO":
        have[0] += f" {scheduling.get('priority')}"
    if scheduling.get("mlockall"):
        have.append("memory locked")
    cpus = scheduling.get("cpu_affinity")
    if isinstance(cpus, list) and len(cpus) == 1:
        have.append(f"CPU {cpus[0]}")
    running = ", ".join(have)
    return f"{prog}: real-time set-up incomplete; not obtained: {missing}; running on {running}"


def _ending(
    config: LoopClientConfig, loop: ControlLoop, *, run_s: float, crashed: bool
) -> RunEnding:
    counters = loop.link.counters.as_dict()
    losses = [release for kind, _, release in loop.events if kind == "link_loss"]
    t0_ns = loop.t0_ns
    return RunEnding(
        server=f"{config.host}:{config.port}",
        connects=int(counters["connects"]),
        connect_failures=int(counters.get("connect_failures", 0)),
        link_up_at_end=bool(loop.link.connected),
        last_drop=str(getattr(loop.link, "last_drop", "none")),
        last_loss_t_s=(losses[-1] - t0_ns) / 1e9 if losses else None,
        run_s=run_s,
        faults=tuple(loop.faults),
        crashed=crashed,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopRun:
    """What a run of the loop left for its report: the scheduling obtained, the exception that
    ended it early (an internal error, recorded as a fault of the run), its outcome and the
    signal that stopped it, if one did."""

    scheduling: dict[str, object]
    crash: Exception | None
    verdict: Verdict
    signal_name: str | None


def run_loop(
    loop: ControlLoop, config: LoopClientConfig, *, now_ns: Callable[[], int], prog: str
) -> LoopRun:
    """Run `loop` to its end under the configured real-time set-up, with the status line and
    the stop signals; its outcome is taken before the caller closes the link."""
    from lpc.realtime import RealtimeSettings

    crash: Exception | None = None
    status = StatusLine(loop, period_s=config.period_s, stream=sys.stderr, enabled=config.status)
    rt = RealtimeSettings(
        realtime=config.realtime,
        priority=config.priority,
        cpu=config.cpu,
        mlock=config.mlock,
        dma_latency=config.dma_latency,
    )
    signals = _SignalStop(loop.request_stop)
    # The status thread starts before the real-time set-up: it stays at normal priority.
    with status, signals.installed(), realtime_session(rt) as sched:
        if sched.notes:
            # Said once, then the run goes on with what was obtained.
            print(realtime_line(sched.notes, sched.as_dict(), prog), file=sys.stderr)
        gc_guard = contextlib.nullcontext() if sched.gc_frozen else _gc_off()
        with gc_guard:
            try:
                loop.run()
            except Exception as exc:  # a bug must not lose the record of the run
                crash = exc
                loop.add_fault("internal_error", f"{type(exc).__name__}: {exc}")
    # Taken before the link closes: was it up at the end of the run?
    run_s = max(0, now_ns() - loop.t0_ns) / 1e9
    verdict = classify(_ending(config, loop, run_s=run_s, crashed=crash is not None))
    scheduling = sched.as_dict()
    if not sched.gc_frozen:
        scheduling["gc_frozen"] = True
    return LoopRun(
        scheduling=scheduling, crash=crash, verdict=verdict, signal_name=signals.signal_name
    )


def finish_run(
    run: LoopRun,
    summary: RunSummary,
    report: dict[str, Any],
    config: LoopClientConfig,
    *,
    prog: str,
    extra_columns: Mapping[str, FloatArray] | None = None,
) -> int:
    """Write the report (stdout without `--report`) and the CSV, say how the run ended; the
    exit status."""
    report["outcome"] = run.verdict.outcome.value
    if config.report_path is not None:
        write_report(Path(config.report_path), report)
    else:
        write_stdout(json.dumps(report, indent=2) + "\n")
    if config.trajectory_path is not None:
        write_trajectory(config.trajectory_path, summary, extra_columns=extra_columns)
    if run.crash is not None:
        traceback.print_exception(run.crash, file=sys.stderr)  # a bug: its developer needs this
    if run.signal_name is not None:
        print(
            f"{prog}: stopped by {run.signal_name} after {summary.duration_s:.3f} s "
            f"({summary.ticks_total} ticks)",
            file=sys.stderr,
        )
    if run.verdict.exit_status != EXIT_OK:
        print(f"{prog}: {run.verdict.message}", file=sys.stderr)
    return run.verdict.exit_status


def client_main(
    command_line: ModelCommandLine[ConfigT],
    run: Callable[[ConfigT], int],
    argv: Sequence[str] | None,
) -> int:
    """A client's `main`: 2 and one line for a usage or configuration error (before the run, or
    a file or value given that cannot work), `EXIT_FAILED` and one line for a run that could not
    go on, else `run`'s status; ``--print-config`` prints the effective configuration."""
    prog = command_line.prog
    try:
        parsed = parse_checked(command_line, argv)
    except (UsageError, ConfigError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if parsed.print_config:
        write_stdout(command_line.as_toml(parsed.config))
        return EXIT_OK
    try:
        # Until the loop's own handlers are in (and after): a signal stops the start or the end.
        with interrupt_on_signals():
            return run(parsed.config)
    except KeyboardInterrupt as exc:
        print(f"{prog}: stopped by {signal_name(exc)} outside the control loop", file=sys.stderr)
        return interrupted_status(exc)
    except (ConfigError, ProfileError) as exc:  # a file or value given that cannot work
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except C5GClientError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
