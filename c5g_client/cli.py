"""`c5g-client`: the LPC. Connects to a `teleop-server`, runs the periodic loop into the pybullet
Smart5 SiX and writes the JSON report (and the per-tick CSV on request).

    c5g-client [--config FILE.toml] [flags that override it] [--print-config]

Exit status (`c5g_client.outcome`): 0 the link was up at the end and no fault was raised; 1 a
fault (the C5G timeout after N consecutive missed cycles: the run ends once the robot stands);
2 a usage or configuration error (one line on stderr, before the run starts: bad flags, a bad
configuration file, an unwritable report path, a profile or TLS CA file that does not load); 3
never connected to the server; 4 the link was lost and not back at the end; 5 the run stopped
on an internal error. Every outcome but 0 says so in one stderr line; the report's ``outcome``
and ``notes`` say it too. SIGINT and SIGTERM end the run after the current tick, with the report.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence
from types import FrameType
from typing import TYPE_CHECKING

from c5g_client.config import ClientConfig
from c5g_client.errors import C5GClientError, ConfigError, ProfileError
from c5g_client.outcome import EXIT_FAILED, EXIT_FAULT, EXIT_OK, RunEnding, Verdict, classify
from c5g_client.report import (
    RunSummary,
    build_report,
    check_writable,
    write_report,
    write_trajectory,
)
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine, Parsed
from teleop_cli.output import write_stdout
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name

if TYPE_CHECKING:
    from c5g_client.loop import ControlLoop

EXIT_FAILURE = EXIT_FAILED
"""A runtime error that is not a fault (one line on stderr); never the usage status."""
__all__ = ["EXIT_FAILURE", "EXIT_FAULT", "EXIT_OK", "EXIT_USAGE", "build_parser", "main", "run"]


COMMAND_LINE = ModelCommandLine(
    ClientConfig,
    prog="c5g-client",
    description="The LPC: a periodic control loop driving a pybullet Comau Smart5 SiX from "
    "the targets a teleop-server streams. Every flag is a key of the --config file.",
    epilog="Exit status: 0 the link was up at the end and no fault was raised; 1 a fault (the "
    "C5G timeout after --fault-after-misses N missed cycles; the run ends once the robot "
    "stands); 2 a usage or configuration error; 3 never connected to --host:--port; 4 the link "
    "was lost and not back at the end; 5 an internal error. Every status but 0 comes with one "
    "line on stderr; the report's 'outcome' and 'notes' say the same.",
)


def build_parser() -> argparse.ArgumentParser:
    """The client's argument parser (its flags are `ClientConfig`'s fields)."""
    return COMMAND_LINE.build_parser()


def _parse(argv: Sequence[str] | None) -> Parsed[ClientConfig]:
    parsed = COMMAND_LINE.parse(argv)
    if not parsed.print_config:
        config = parsed.config
        for path, flag in (
            (config.report_path, "--report"),
            (config.trajectory_path, "--trajectory"),
        ):
            if path is not None:
                check_writable(path, flag)
    return parsed


def parse_config(argv: Sequence[str] | None) -> ClientConfig:
    """The validated configuration of a command line; `UsageError` or `ConfigError` if bad."""
    return _parse(argv).config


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


def realtime_line(notes: Sequence[str], scheduling: dict[str, object]) -> str:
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
    return f"c5g-client: real-time set-up incomplete; not obtained: {missing}; running on {running}"


def _ending(config: ClientConfig, loop: ControlLoop, *, run_s: float, crashed: bool) -> RunEnding:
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


def run(config: ClientConfig) -> int:
    """One run of the client with `config`; returns the exit status."""
    # Imported here: pybullet and Ruckig load in a few hundred ms, not needed for --help.
    from c5g_client.assembly import open_loop
    from c5g_client.feedforward import feedforward_in_effect
    from c5g_client.realtime import RealtimeSettings, realtime_session
    from c5g_client.status import StatusLine
    from c5g_client.summary import summarize

    period_s = config.period_s
    crash: Exception | None = None
    with open_loop(config) as assembled:
        loop, profile = assembled.loop, assembled.parts.profile
        status = StatusLine(loop, period_s=period_s, stream=sys.stderr, enabled=config.status)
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
                print(realtime_line(sched.notes, sched.as_dict()), file=sys.stderr)
            gc_guard = contextlib.nullcontext() if sched.gc_frozen else _gc_off()
            with gc_guard:
                try:
                    loop.run()
                except Exception as exc:  # a bug must not lose the record of the run
                    crash = exc
                    loop.add_fault("internal_error", f"{type(exc).__name__}: {exc}")
        # Taken before the link closes: was it up at the end of the run?
        run_s = max(0, assembled.parts.timer.clock.now_ns() - loop.t0_ns) / 1e9
        verdict = classify(_ending(config, loop, run_s=run_s, crashed=crash is not None))
    scheduling = sched.as_dict()
    if not sched.gc_frozen:
        scheduling["gc_frozen"] = True
    summary = summarize(
        loop,
        scheduling=scheduling,
        interpolator=config.interpolator.value
        + (
            " (feed-forward velocity)"
            if feedforward_in_effect(config.feedforward, config.interpolator.value) == "velocity"
            else ""
        ),
        profile=profile.name,
        notes=(verdict.message,),
    )
    report = build_report(summary)
    report["outcome"] = verdict.outcome.value
    if config.report_path is not None:
        write_report(config.report_path, report)
    else:
        write_stdout(json.dumps(report, indent=2) + "\n")
    if config.trajectory_path is not None:
        write_trajectory(config.trajectory_path, summary)
    if crash is not None:
        traceback.print_exception(crash, file=sys.stderr)  # a bug: its developer needs this
    _closing_lines(verdict, signals.signal_name, summary)
    return verdict.exit_status


def _closing_lines(verdict: Verdict, signal_name: str | None, summary: RunSummary) -> None:
    """What stopped the run, if a signal did; then the outcome, unless it is the plain ok."""
    if signal_name is not None:
        print(
            f"c5g-client: stopped by {signal_name} after {summary.duration_s:.3f} s "
            f"({summary.ticks_total} ticks)",
            file=sys.stderr,
        )
    if verdict.exit_status != EXIT_OK:
        print(f"c5g-client: {verdict.message}", file=sys.stderr)


def exit_status(summary: RunSummary) -> int:
    """The fault status when the run raised a fault (the C5G would need a reset), else 0: the
    part of the outcome a summary alone tells (the link's state at the end is `classify`'s)."""
    return EXIT_FAULT if summary.faults else EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parsed = _parse(argv)
    except (UsageError, ConfigError) as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if parsed.print_config:
        write_stdout(COMMAND_LINE.as_toml(parsed.config))
        return EXIT_OK
    try:
        # Until the loop's own handlers are in (and after): a signal stops the start or the end.
        with interrupt_on_signals():
            return run(parsed.config)
    except KeyboardInterrupt as exc:
        print(f"c5g-client: stopped by {signal_name(exc)} outside the control loop",
              file=sys.stderr)  # fmt: skip
        return interrupted_status(exc)
    except (ConfigError, ProfileError) as exc:  # a file or value given that cannot work
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except C5GClientError as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
