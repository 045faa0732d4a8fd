"""`teleop-server`: stream a skeleton source as robot targets to every connected LPC.

    teleop-server --source {synthetic | FILE.jsonl | FILE.bvh} --mode {joints,ik} ...
    teleop-server convert-bvh IN.bvh OUT.jsonl

Exit codes: 0 done (``--once`` finished, or SIGINT/SIGTERM), 1 the run failed (a source that cannot
be read, a port in use, a bad host), 2 a usage error (a bad flag or flag value). Errors are one line
on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import logging
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from pydantic import ValidationError

from teleop_server.config import (
    DEFAULT_CLIENT_QUEUE_PACKETS,
    DEFAULT_FILTER_WINDOW,
    DEFAULT_HOST,
    DEFAULT_PORT,
    DEFAULT_RATE_HZ,
    DEFAULT_SNDBUF_BYTES,
    ServerConfig,
    flag_of,
)
from teleop_server.errors import TeleopServerError
from teleop_server.filter import FILTER_NAMES
from teleop_server.nao.gestures import (
    DEFAULT_CROUCH_THRESHOLD_M,
    DEFAULT_STEP_THRESHOLD_M,
    DEFAULT_TURN_THRESHOLD_DEG,
)
from teleop_server.nao.walk import (
    DEFAULT_SIDE_SPEED_M_S,
    DEFAULT_TURN_SPEED_RAD_S,
    DEFAULT_WALK_SPEED_M_S,
)
from teleop_server.one_euro import DEFAULT_BETA, DEFAULT_D_CUTOFF_HZ, DEFAULT_MIN_CUTOFF_HZ
from teleop_server.send_log import SendLog
from teleop_server.server import FramePipeline, FrameSource, TeleopServer

PROG = "teleop-server"
EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2

logger = logging.getLogger("teleop_server")

LoopFactory = Callable[[], asyncio.AbstractEventLoop]


class _UsageError(Exception):
    """A command line that cannot be run; the message is one line."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises instead of printing usage and exiting."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def _server_parser() -> _Parser:
    parser = _Parser(
        prog=PROG,
        description="Stream a tracked skeleton as 57-byte robot target packets over TCP "
        "(the ROS-PC of the Comau C5G Open teleoperation chain).",
        epilog=f"Also: {PROG} convert-bvh IN.bvh OUT.jsonl (convert motion capture to JSON Lines).",
    )
    add = parser.add_argument
    add("--source", default="synthetic", help="synthetic, FILE.jsonl or FILE.bvh (synthetic)")
    add("--robot", choices=("comau", "nao"), default="comau",
        help="comau: j/i packets; nao: a (arms) and w (walk, posture) packets (comau)")  # fmt: skip
    add("--mode", choices=("joints", "ik"), default="joints", help="packet mode (joints)")
    add("--arm", choices=("left", "right"), default="left", help="driving arm (left)")
    add(
        "--filter-window",
        type=int,
        default=DEFAULT_FILTER_WINDOW,
        metavar="N",
        help=f"moving-average window, 1 = off ({DEFAULT_FILTER_WINDOW})",
    )
    add("--filter", choices=FILTER_NAMES, default="moving-average",
        help="filter after retargeting: eq. 4.13's moving average (--filter-window), the One "
        "Euro filter of Casiez et al. 2012 (--one-euro-*), or none (moving-average)")  # fmt: skip
    add("--one-euro-min-cutoff", dest="one_euro_min_cutoff_hz", type=float,
        default=DEFAULT_MIN_CUTOFF_HZ, metavar="HZ",
        help=f"One Euro: cutoff of a still value ({DEFAULT_MIN_CUTOFF_HZ:g})")  # fmt: skip
    add("--one-euro-beta", type=float, default=DEFAULT_BETA, metavar="PER_RAD",
        help=f"One Euro: cutoff increase per unit of speed ({DEFAULT_BETA:g})")  # fmt: skip
    add("--one-euro-d-cutoff", dest="one_euro_d_cutoff_hz", type=float,
        default=DEFAULT_D_CUTOFF_HZ, metavar="HZ",
        help=f"One Euro: cutoff of the speed estimate ({DEFAULT_D_CUTOFF_HZ:g})")  # fmt: skip
    add("--host", default=DEFAULT_HOST, help=f"address to listen on ({DEFAULT_HOST})")
    add("--port", type=int, default=DEFAULT_PORT, help=f"TCP port, 0 = any free ({DEFAULT_PORT})")
    add(
        "--pace",
        choices=("realtime", "none"),
        default="realtime",
        help="realtime: each frame at its recorded time; none: as fast as possible (realtime)",
    )
    add("--rate", dest="rate_hz", type=float, default=DEFAULT_RATE_HZ, metavar="HZ",
        help=f"synthetic operator frame rate ({DEFAULT_RATE_HZ:g})")  # fmt: skip
    add("--duration", dest="duration_s", type=float, metavar="S",
        help="end the source after S seconds of its time (forever)")  # fmt: skip
    add("--seed", type=int, default=0, help="synthetic operator seed (0)")
    add("--noise-mm", type=float, default=0.0, metavar="SIGMA",
        help="synthetic operator: seeded Gaussian noise on every point, mm (0)")  # fmt: skip
    add("--bvh-mapping", metavar="NAME", help="BVH joint-name mapping (detected)")
    add("--loop-source", action="store_true", help="replay a finite source forever")
    add("--wait-clients", type=int, default=0, metavar="N",
        help="start the source once N clients are connected (0)")  # fmt: skip
    add("--once", action="store_true",
        help="exit 0 once the source is exhausted and every packet is written")  # fmt: skip
    add("--send-log", metavar="FILE", help="write 'seq frame_ns sent_ns' per packet")
    add("--max-clients", type=int, metavar="N", help="refuse connections beyond N (no limit)")
    add("--allow", action="append", default=[], metavar="CIDR",
        help="admit only peers in CIDR (repeatable; default: every peer)")  # fmt: skip
    add("--ik-scale", type=float, default=1000.0, metavar="MM_PER_M",
        help="ik mode: mm of robot per m of operator (1000)")  # fmt: skip
    add("--ik-offset-mm", type=float, nargs=3, default=(2000.0, 0.0, 1200.0),
        metavar=("X", "Y", "Z"),
        help="ik mode: offsets added to x, y, z (2000 0 1200)")  # fmt: skip
    add("--ik-orientation-deg", type=float, nargs=3, default=(0.0, 135.0, 0.0),
        metavar=("PHI", "THETA", "PSI"),
        help="ik mode: fixed flange orientation, ZYZ degrees (0 135 0)")  # fmt: skip
    add("--hand-length", dest="hand_length_m", type=float, default=0.18, metavar="M",
        help="hand length for a hand point cloud (0.18)")  # fmt: skip
    nao = parser.add_argument_group("--robot nao")
    nao.add_argument("--commands", metavar="FILE",
        help="timed recognised utterances 'T TEXT [@ CONFIDENCE]', - for stdin (none)")  # fmt: skip
    for flag, dest, default, metavar, what in (
        ("--step-threshold", "step_threshold_m", DEFAULT_STEP_THRESHOLD_M, "M",
         "operator's step that walks the robot"),
        ("--turn-threshold", "turn_threshold_deg", DEFAULT_TURN_THRESHOLD_DEG, "DEG",
         "operator's turn that turns the robot"),
        ("--crouch-threshold", "crouch_threshold_m", DEFAULT_CROUCH_THRESHOLD_M, "M",
         "neck drop that crouches the robot"),
        ("--walk-speed", "walk_speed_m_s", DEFAULT_WALK_SPEED_M_S, "M_S",
         "forward and backward walking speed"),
        ("--side-speed", "side_speed_m_s", DEFAULT_SIDE_SPEED_M_S, "M_S", "sideways speed"),
        ("--turn-speed", "turn_speed_rad_s", DEFAULT_TURN_SPEED_RAD_S, "RAD_S", "turning speed"),
    ):  # fmt: skip
        nao.add_argument(flag, dest=dest, type=float, default=default, metavar=metavar,
                         help=f"{what} ({default:g})")  # fmt: skip
    add("--tls-cert", metavar="PEM", help="serve over TLS with this certificate chain (off)")
    add("--tls-key", metavar="PEM", help="the TLS private key, if not in --tls-cert")
    add(
        "--log-level",
        type=str.upper,
        choices=("DEBUG", "INFO", "WARNING", "ERROR"),
        default="INFO",
        help="stderr log level (INFO)",
    )
    advanced = parser.add_argument_group("advanced")
    advanced.add_argument(
        "--loop",
        choices=("auto", "uvloop", "asyncio"),
        default="auto",
        help="event loop: uvloop where installed (auto), or force one, for comparisons",
    )
    advanced.add_argument(
        "--rt-priority",
        type=int,
        default=0,
        metavar="N",
        help="run under SCHED_FIFO at priority N, best effort (0 = normal scheduling); "
        "with --pace none the server then keeps a CPU to itself",
    )
    advanced.add_argument(
        "--client-queue",
        type=int,
        default=DEFAULT_CLIENT_QUEUE_PACKETS,
        metavar="PACKETS",
        help=f"per-client backlog before the oldest packets drop ({DEFAULT_CLIENT_QUEUE_PACKETS})",
    )
    advanced.add_argument(
        "--sndbuf-bytes",
        type=int,
        default=DEFAULT_SNDBUF_BYTES,
        metavar="BYTES",
        help=f"kernel send buffer per client, 0 = OS default ({DEFAULT_SNDBUF_BYTES})",
    )
    return parser


def build_parser() -> argparse.ArgumentParser:
    """The server's argument parser (for tools that check command lines against it)."""
    return _server_parser()


def _convert_parser() -> _Parser:
    parser = _Parser(
        prog=f"{PROG} convert-bvh",
        description="Convert a BVH motion capture file to a JSON Lines skeleton recording.",
    )
    parser.add_argument("input", metavar="IN.bvh")
    parser.add_argument("output", metavar="OUT.jsonl")
    return parser


def _config_from(namespace: argparse.Namespace) -> ServerConfig:
    try:
        return ServerConfig(**vars(namespace))
    except ValidationError as exc:
        raise _UsageError(_one_line(exc)) from exc


def _one_line(exc: ValidationError) -> str:
    parts = []
    for error in exc.errors():
        message = str(error["msg"]).removeprefix("Value error, ")
        field = ".".join(str(p) for p in error["loc"][:1])
        parts.append(f"{flag_of(field)}: {message}" if field else message)
    return "; ".join(parts)


def _loop_factory(choice: str) -> tuple[LoopFactory, str, str | None]:
    """The event loop to run on, its name for the log, and a note when uvloop is missing."""
    if choice in ("auto", "uvloop"):
        try:
            import uvloop
        except ImportError as exc:
            if choice == "uvloop":
                raise _UsageError("--loop uvloop: uvloop is not installed") from exc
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


def _pipeline(config: ServerConfig) -> FramePipeline:
    """The retargeting pipeline of the robot the stream is for."""
    if config.robot == "nao":
        from teleop_server.nao.setup import nao_pipeline

        return nao_pipeline(config)
    from teleop_server.pipeline import TargetPipeline
    from teleop_server.retarget import RetargetConfig

    return TargetPipeline(
        RetargetConfig(
            mode=config.mode,
            arm=config.arm,
            hand_length_m=config.hand_length_m,
            ik_scale_mm_per_m=config.ik_scale,
            ik_offset_mm=config.ik_offset_mm,
            ik_orientation_deg=config.ik_orientation_deg,
        ),
        filter=config.filter_settings,
    )


def _run_server(config: ServerConfig) -> int:
    # Imported here so that `--help` and usage errors stay fast and independent of them.
    from teleop_server.nao.pipeline import NaoPipeline
    from teleop_server.sources import open_source

    factory, loop_name, note = _loop_factory(config.loop)
    _setup_logging(config.log_level)
    if note:
        logger.warning(note)
    if config.rt_priority:
        _set_realtime_priority(config.rt_priority)
    try:
        pipeline = _pipeline(config)
    except (ValidationError, ValueError) as exc:
        raise _UsageError(f"cannot retarget with these options: {exc}") from exc

    def reopen() -> FrameSource:
        return open_source(
            config.source,
            rate_hz=config.rate_hz,
            duration_s=config.duration_s,
            seed=config.seed,
            noise_mm=config.noise_mm,
            bvh_mapping=config.bvh_mapping,
        )

    source = reopen()
    send_log = SendLog(config.send_log) if config.send_log is not None else None
    server = TeleopServer(
        config,
        source=source,
        pipeline=pipeline,
        reopen=reopen,
        send_log=send_log,
        loop_name=loop_name,
    )
    # A loaded recording is hundreds of thousands of long-lived objects: freeze them out of the
    # collector so that a full collection cannot stall the stream for milliseconds.
    gc.collect()
    gc.freeze()
    loop = factory()
    try:
        asyncio.set_event_loop(loop)
        loop.run_until_complete(server.run())
        if isinstance(pipeline, NaoPipeline):
            logger.info("nao: %s", pipeline.summary())
    finally:
        try:
            loop.run_until_complete(loop.shutdown_asyncgens())
        finally:
            asyncio.set_event_loop(None)
            loop.close()
            if send_log is not None:
                send_log.close()
    return EXIT_OK


def _run_convert(argv: Sequence[str]) -> int:
    from teleop_server.convert import convert_bvh

    args = _convert_parser().parse_args(argv)
    frames = convert_bvh(args.input, args.output)
    print(f"wrote {frames} frames to {args.output}", file=sys.stderr)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-server`; returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        if args and args[0] == "convert-bvh":
            return _run_convert(args[1:])
        return _run_server(_config_from(_server_parser().parse_args(args)))
    except _UsageError as exc:
        print(f"{PROG}: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except TeleopServerError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_OK
    except SystemExit as exc:  # --help and --version print and "exit": return instead
        return exc.code if isinstance(exc.code, int) else EXIT_OK
