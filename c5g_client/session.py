"""One run of the control loop as a client process runs it, for any robot: the live status line,
SIGINT/SIGTERM as a stop request, the real-time set-up and the GC guard around `loop.run()`;
then the report and the per-tick CSV. `c5g-client` (the Smart5 SiX) and `nao-client` build
their own link, stage, interpolator and robot stand-in and share this.
"""

from __future__ import annotations

import contextlib
import gc
import json
import signal
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

from c5g_client.components import FloatArray
from c5g_client.config import LoopClientConfig
from c5g_client.errors import C5GClientError, ConfigError, ProfileError
from c5g_client.loop import ControlLoop
from c5g_client.realtime import RealtimeSettings, realtime_session
from c5g_client.report import RunSummary, check_writable, write_report, write_trajectory
from c5g_client.status import StatusLine
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine, Parsed

__all__ = ["client_main", "parse_checked", "run_loop", "write_outputs"]

ConfigT = TypeVar("ConfigT", bound=LoopClientConfig)
EXIT_OK = 0
EXIT_FAILURE = 1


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


@contextlib.contextmanager
def _stop_on_signals(stop: Callable[[], None]) -> Iterator[None]:
    """SIGINT and SIGTERM set the loop's stop flag; the loop ends its tick and reports."""

    def handler(signum: int, frame: FrameType | None) -> None:
        stop()

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def run_loop(
    loop: ControlLoop,
    *,
    realtime: RealtimeSettings,
    period_s: float,
    status: bool | None,
    prog: str,
) -> tuple[dict[str, object], Exception | None]:
    """Run `loop` to its end; the scheduling obtained and the exception that ended the run early
    (an internal error, recorded as a fault of the run: the report still says what happened)."""
    crash: Exception | None = None
    line = StatusLine(loop, period_s=period_s, stream=sys.stderr, enabled=status)
    # The status thread starts before the real-time set-up: it stays at normal priority.
    with line, _stop_on_signals(loop.request_stop), realtime_session(realtime) as sched:
        if sched.notes:
            # Said once, then the run goes on with what was obtained.
            print(
                f"{prog}: real-time set-up incomplete, running on: " + "; ".join(sched.notes),
                file=sys.stderr,
            )
        gc_guard = contextlib.nullcontext() if sched.gc_frozen else _gc_off()
        with gc_guard:
            try:
                loop.run()
            except Exception as exc:  # a bug must not lose the record of the run
                crash = exc
                loop.add_fault("internal_error", f"{type(exc).__name__}: {exc}")
    scheduling = sched.as_dict()
    if not sched.gc_frozen:
        scheduling["gc_frozen"] = True
    return scheduling, crash


def write_outputs(
    report: Mapping[str, Any],
    summary: RunSummary,
    *,
    report_path: Path | None,
    trajectory_path: Path | None,
    extra_columns: Mapping[str, FloatArray] | None = None,
) -> None:
    """The JSON report to `report_path` (stdout when None) and the CSV to `trajectory_path`."""
    if report_path is not None:
        write_report(report_path, report)
    else:
        json.dump(report, sys.stdout, indent=2)
        sys.stdout.write("\n")
    if trajectory_path is not None:
        write_trajectory(trajectory_path, summary, extra_columns=extra_columns)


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


def client_main(
    command_line: ModelCommandLine[ConfigT],
    run: Callable[[ConfigT], int],
    argv: Sequence[str] | None,
) -> int:
    """A client's `main`: 2 and one line for a usage or configuration error (before the run, or
    a file or value given that cannot work), 1 and one line for a run that failed, else `run`'s
    status; ``--print-config`` prints the effective configuration."""
    prog = command_line.prog
    try:
        parsed = parse_checked(command_line, argv)
    except (UsageError, ConfigError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if parsed.print_config:
        sys.stdout.write(command_line.as_toml(parsed.config))
        return EXIT_OK
    try:
        return run(parsed.config)
    except (ConfigError, ProfileError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except C5GClientError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
