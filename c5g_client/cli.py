"""`c5g-client`: the LPC. Connects to a `teleop-server`, runs the periodic loop into the pybullet
Smart5 SiX and writes the JSON report (and the per-tick CSV on request).

    c5g-client [--config FILE.toml] [flags that override it] [--print-config]

Exit status: 0 after a normal run, 1 when a fault was raised during the run (the C5G timeout
after consecutive misses) or the run failed, 2 for a usage or configuration error only (one line
on stderr, before the run starts: bad flags, a bad configuration file, an unwritable report path,
a profile or TLS CA file that does not load).
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import signal
import sys
from collections.abc import Iterator, Sequence
from types import FrameType

from c5g_client.config import ClientConfig
from c5g_client.errors import C5GClientError, ConfigError, ProfileError
from c5g_client.report import (
    RunSummary,
    build_report,
    check_writable,
    write_report,
    write_trajectory,
)
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine, Parsed

EXIT_OK = 0
EXIT_FAULT = 1
EXIT_FAILURE = 1
"""A runtime error that is not a fault (one line on stderr); never the usage status."""


COMMAND_LINE = ModelCommandLine(
    ClientConfig,
    prog="c5g-client",
    description="The LPC: a periodic control loop driving a pybullet Comau Smart5 SiX from "
    "the targets a teleop-server streams. Every flag is a key of the --config file.",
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


@contextlib.contextmanager
def _stop_on_signals(stop: object) -> Iterator[None]:
    """SIGINT and SIGTERM set the loop's stop flag; the loop ends its tick and reports."""

    def handler(signum: int, frame: FrameType | None) -> None:
        stop()  # type: ignore[operator]

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def run(config: ClientConfig) -> int:
    """One run of the client with `config`; returns the exit status."""
    # Imported here: pybullet and Ruckig load in a few hundred ms, not needed for --help.
    from c5g_client.assembly import open_loop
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
        # The status thread starts before the real-time set-up: it stays at normal priority.
        with status, _stop_on_signals(loop.request_stop), realtime_session(rt) as sched:
            if sched.notes:
                # Said once, then the run goes on with what was obtained.
                print(
                    "c5g-client: real-time set-up incomplete, running on: "
                    + "; ".join(sched.notes),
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
    summary = summarize(
        loop,
        scheduling=scheduling,
        interpolator=config.interpolator.value
        + (f" (feed-forward {config.feedforward})" if config.feedforward != "none" else ""),
        profile=profile.name,
    )
    report = build_report(summary)
    if config.report_path is not None:
        write_report(config.report_path, report)
    else:
        json.dump(report, sys.stdout, indent=2)
        sys.stdout.write("\n")
    if config.trajectory_path is not None:
        write_trajectory(config.trajectory_path, summary)
    if crash is not None:
        raise crash
    return exit_status(summary)


def exit_status(summary: RunSummary) -> int:
    """1 when the run raised a fault (the C5G would need a reset), else 0."""
    return EXIT_FAULT if summary.faults else EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parsed = _parse(argv)
    except (UsageError, ConfigError) as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if parsed.print_config:
        sys.stdout.write(COMMAND_LINE.as_toml(parsed.config))
        return EXIT_OK
    try:
        return run(parsed.config)
    except (ConfigError, ProfileError) as exc:  # a file or value given that cannot work
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except C5GClientError as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
