"""One run of the control loop as a client process runs it, for any robot: the command line's
checks, the live status line, SIGINT/SIGTERM as a stop request, the real-time set-up and the GC
guard around `loop.run()`, the run's outcome (`lpc.outcome`), the report and the per-tick
CSV with the robot kit's extras, the closing lines and the exit status.

Every client is the same three steps (`c5g-client`, `nao-client`)::

    def main(argv):                                    # usage errors, --print-config, signals
        return client_main(COMMAND_LINE, run_config, argv)

    def run_config(config):                            # config -> kit -> assemble -> run
        with assemble(config, Kit.from_config(config)) as assembled:
            return run(assembled, prog=PROG)
"""

from __future__ import annotations

import contextlib
import errno
import gc
import json
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

from lpc.assembly import Assembled
from lpc.components import FloatArray, SimLike, TargetStage
from lpc.config import LoopClientConfig
from lpc.errors import ConfigError, LpcError, ProfileError
from lpc.loop import ControlLoop
from lpc.outcome import EXIT_FAILED, EXIT_OK, RunEnding, Verdict, classify
from lpc.realtime import realtime_session
from lpc.report import (
    RunSummary,
    build_report,
    check_writable,
    write_report,
    write_trajectory,
)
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
    "run",
    "run_loop",
]

ConfigT = TypeVar("ConfigT", bound=LoopClientConfig)
SimT = TypeVar("SimT", bound=SimLike)
StageT = TypeVar("StageT", bound=TargetStage)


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


def realtime_line(notes: Sequence[str], scheduling: dict[str, object], prog: str) -> str:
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


def _last_drop(link: object) -> str:
    """Why the link's last connection ended, as said to the user: a bare socket error with its
    errno's name and text (`EHOSTUNREACH: No route to host`), the other reasons as they are."""
    reason = str(getattr(link, "last_drop", "none"))
    err = int(getattr(link, "last_errno", 0) or 0)
    if reason == "socket error" and err:
        return f"{reason} ({errno.errorcode.get(err, str(err))}: {os.strerror(err)})"
    return reason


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
        last_drop=_last_drop(loop.link),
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


def run_loop(assembled: Assembled[Any, Any], *, prog: str) -> LoopRun:
    """Run the assembled loop to its end under its real-time set-up, with the status line and
    the stop signals; its outcome is taken before the link closes."""
    loop, config = assembled.loop, assembled.config
    now_ns = assembled.parts.timer.clock.now_ns
    crash: Exception | None = None
    status = StatusLine(loop, period_s=assembled.period.s, stream=sys.stderr, enabled=config.status)
    signals = _SignalStop(loop.request_stop)
    # The status thread starts before the real-time set-up: it stays at normal priority.
    with status, signals.installed(), realtime_session(assembled.realtime) as sched:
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


def run(assembled: Assembled[SimT, StageT], *, prog: str) -> int:
    """One run of an assembled loop, as every client runs it: the loop to its end
    (`run_loop`), the robot kit's extras taken while its stand-in is open, then everything the
    root opened closed, the report and the CSV written (`finish_run`); the exit status."""
    from lpc.summary import summarize  # numpy's post-run statistics, not needed for --help

    ran = run_loop(assembled, prog=prog)
    extras = assembled.extras()
    summary = summarize(
        assembled.loop,
        scheduling=ran.scheduling,
        interpolator=extras.interpolator,
        profile=assembled.description.name,
        robot=assembled.description.kit,
        notes=(ran.verdict.message,),
        more_packets=extras.packets,
        more_sections=extras.sections,
    )
    assembled.close()
    ticks = len(summary.trace)
    columns = {name: column[:ticks] for name, column in extras.columns.items()}
    report = build_report(summary)
    return finish_run(ran, summary, report, assembled.config, prog=prog, extra_columns=columns)


def finish_run(
    ran: LoopRun,
    summary: RunSummary,
    report: dict[str, Any],
    config: LoopClientConfig,
    *,
    prog: str,
    extra_columns: Mapping[str, FloatArray] | None = None,
) -> int:
    """Write the report (stdout without `--report`) and the CSV, say how the run ended; the
    exit status."""
    report["outcome"] = ran.verdict.outcome.value
    if config.report_path is not None:
        write_report(Path(config.report_path), report)
    else:
        write_stdout(json.dumps(report, indent=2) + "\n")
    if config.trajectory_path is not None:
        write_trajectory(config.trajectory_path, summary, extra_columns=extra_columns)
    if ran.crash is not None:
        traceback.print_exception(ran.crash, file=sys.stderr)  # a bug: its developer needs this
    if ran.signal_name is not None:
        print(
            f"{prog}: stopped by {ran.signal_name} after {summary.duration_s:.3f} s "
            f"({summary.ticks_total} ticks)",
            file=sys.stderr,
        )
    if ran.verdict.exit_status != EXIT_OK:
        print(f"{prog}: {ran.verdict.message}", file=sys.stderr)
    return ran.verdict.exit_status


def client_main(
    command_line: ModelCommandLine[ConfigT],
    run_config: Callable[[ConfigT], int],
    argv: Sequence[str] | None,
) -> int:
    """A client's `main`: 2 and one line for a usage or configuration error (before the run, or
    a file or value given that cannot work), `EXIT_FAILED` and one line for a run that could not
    go on, else `run_config`'s status; ``--print-config`` prints the effective configuration."""
    prog = command_line.prog
    try:
        parsed = parse_checked(command_line, argv)
    except (UsageError, ConfigError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help prints and "exits": a return here, as every tool's
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    if parsed.print_config:
        write_stdout(command_line.as_toml(parsed.config))
        return EXIT_OK
    try:
        # Until the loop's own handlers are in (and after): a signal stops the start or the end.
        with interrupt_on_signals():
            return run_config(parsed.config)
    except KeyboardInterrupt as exc:
        print(f"{prog}: stopped by {signal_name(exc)} outside the control loop", file=sys.stderr)
        return interrupted_status(exc)
    except (ConfigError, ProfileError) as exc:  # a file or value given that cannot work
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except LpcError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
