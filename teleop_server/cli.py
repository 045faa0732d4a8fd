"""`teleop-server`: stream a skeleton source as robot targets to every connected LPC.

    teleop-server --source {synthetic | FILE.jsonl | FILE.bvh | camera[:N] | VIDEO | FOLDER} ...
    teleop-server --config FILE.toml [flags that override it] [--print-config]
    teleop-server convert-bvh IN.bvh OUT.jsonl

Exit codes: 0 done (``--once`` finished, or SIGINT/SIGTERM), 1 the run failed (a source that cannot
be read, a port in use, a bad host), 2 a usage error (a bad flag or flag value; a camera that cannot
be opened, a video or image folder that is missing or cannot be decoded). Errors are one line on
stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import logging
import os
import sys
from collections.abc import Callable, Sequence

from pydantic import ValidationError

from run_files.errors import RunFileError
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.output import write_stdout
from teleop_cli.parser import ArgumentParser
from teleop_cli.signals import interrupt_on_signals, signal_name
from teleop_server.config import ServerConfig
from teleop_server.errors import MediaError, TeleopServerError

PROG = "teleop-server"
EXIT_OK = 0
EXIT_FAILURE = 1

logger = logging.getLogger("teleop_server")

LoopFactory = Callable[[], asyncio.AbstractEventLoop]


COMMAND_LINE = ModelCommandLine(
    ServerConfig,
    prog=PROG,
    description="Stream a tracked skeleton as 57-byte robot target packets over TCP "
    "(the ROS-PC of the Comau C5G Open teleoperation chain). Every flag is a key of the "
    "--config file.",
    epilog=f"Also: {PROG} convert-bvh IN.bvh OUT.jsonl (convert motion capture to JSON Lines).",
)


def build_parser() -> argparse.ArgumentParser:
    """The server's argument parser (its flags are `ServerConfig`'s fields)."""
    return COMMAND_LINE.build_parser()


def _convert_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog=f"{PROG} convert-bvh",
        description="Convert a BVH motion capture file to a JSON Lines skeleton recording.",
    )
    parser.add_argument("input", metavar="IN.bvh")
    parser.add_argument("output", metavar="OUT.jsonl")
    return parser


def _loop_factory(choice: str) -> tuple[LoopFactory, str, str | None]:
    """The event loop to run on, its name for the log, and a note when uvloop is missing."""
    if choice in ("auto", "uvloop"):
        try:
            import uvloop
        except ImportError as exc:
            if choice == "uvloop":
                raise UsageError("--loop uvloop: uvloop is not installed") from exc
            return (
                asyncio.new_event_loop,
                "asyncio",
                "uvloop is not installed: default asyncio loop",
            )
        return uvloop.new_event_loop, f"uvloop {getattr(uvloop, '__version__', '?')}", None
    return asyncio.new_event_loop, "asyncio", None


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Logs to whatever sys.stderr is at the time (tests call main() repeatedly)."""

    def emit(self, record: logging.LogRecord) -> None:
        self.stream = sys.stderr
        super().emit(record)


def _setup_logging(level: str) -> None:
    handler = next((h for h in logger.handlers if isinstance(h, _StderrHandler)), None)
    if handler is None:
        handler = _StderrHandler(sys.stderr)
        handler.setFormatter(
            logging.Formatter(
                "%(asctime)s.%(msecs)03d %(levelname)s %(message)s", datefmt="%H:%M:%S"
            )
        )
        logger.addHandler(handler)
    logger.setLevel(level)


def _set_realtime_priority(priority: int) -> None:
    """SCHED_FIFO for this process, best effort: a refusal is a warning, not a failure."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError) as exc:
        reason = getattr(exc, "strerror", None) or "not supported on this platform"
        logger.warning(
            "SCHED_FIFO priority %d not obtained (%s): normal scheduling", priority, reason
        )
    else:
        logger.info("running under SCHED_FIFO priority %d", priority)


def _run_server(config: ServerConfig) -> int:
    # Imported here so that `--help` and usage errors stay fast and independent of them.
    from teleop_server.assembly import assemble, build_pipeline, open_source
    from teleop_server.errors import Ros2Error

    factory, loop_name, note = _loop_factory(config.loop)
    _setup_logging(config.log_level)
    if note:
        logger.warning(note)
    if config.rt_priority:
        _set_realtime_priority(config.rt_priority)
    try:
        pipeline = build_pipeline(config)
    except (ValidationError, ValueError) as exc:
        raise UsageError(f"cannot retarget with these options: {exc}") from exc
    try:
        source = open_source(config)
    except MediaError as exc:  # the flag names an input that cannot be used: a usage error
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Ros2Error as exc:  # a topic that is none, an endpoint that does not answer, at start
        raise UsageError(str(exc)) from exc
    parts = assemble(config, loop_name=loop_name, pipeline=pipeline, source=source)
    server = parts.server
    # A loaded recording is hundreds of thousands of long-lived objects: freeze them out of the
    # collector so that a full collection cannot stall the stream for milliseconds.
    gc.collect()
    gc.freeze()
    loop = factory()
    try:
        asyncio.set_event_loop(loop)
        loop.run_until_complete(server.run())
        said = pipeline.summary()
        if said is not None:
            logger.info("%s: %s", config.robot, said)
    finally:
        try:
            loop.run_until_complete(loop.shutdown_asyncgens())
        finally:
            asyncio.set_event_loop(None)
            loop.close()
            parts.close()
    return EXIT_OK


def _run_convert(argv: Sequence[str]) -> int:
    from teleop_server.sources.recordings.convert import convert_bvh

    args = _convert_parser().parse_args(argv)
    frames = convert_bvh(args.input, args.output)
    print(f"wrote {frames} frames to {args.output}", file=sys.stderr)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-server`; returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        # SIGINT and SIGTERM alike, also while a recording loads: once the server runs, its
        # event loop handles them (a clean stop, the shutdown summary, exit 0).
        with interrupt_on_signals():
            if args and args[0] == "convert-bvh":
                return _run_convert(args[1:])
            parsed = COMMAND_LINE.parse(args)
            if parsed.print_config:
                write_stdout(COMMAND_LINE.as_toml(parsed.config))
                return EXIT_OK
            return _run_server(parsed.config)
    except UsageError as exc:
        print(f"{PROG}: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except (TeleopServerError, RunFileError) as exc:  # RunFileError: a log cannot be written
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt as exc:
        print(f"{PROG}: stopped by {signal_name(exc)}", file=sys.stderr)
        return EXIT_OK
    except SystemExit as exc:  # --help and --version print and "exit": return instead
        return exc.code if isinstance(exc.code, int) else EXIT_OK
