"""`c5g-client`: the LPC. Connects to a `teleop-server`, runs the periodic loop into the pybullet
Smart5 SiX and writes the JSON report (and the per-tick CSV on request).

Exit status: 0 after a normal run, 1 when a fault was raised during the run (the C5G timeout
after consecutive misses), 2 for a usage or configuration error (one line on stderr, before the
run starts: bad flags, an unwritable report path, a profile that does not load).
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import signal
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import NoReturn

from pydantic import ValidationError

from c5g_client.config import (
    ALLOWED_PERIODS_MS,
    DEFAULT_PORT,
    DEFAULT_PRIORITY,
    DEFAULT_STALE_TIMEOUT_MS,
    ClientConfig,
    ModalityName,
)
from c5g_client.errors import C5GClientError, ConfigError
from c5g_client.feedforward import DEFAULT_LEAD as FF_DEFAULT_LEAD
from c5g_client.feedforward import DEFAULT_OVERSHOOT_DEG as FF_DEFAULT_OVERSHOOT_DEG
from c5g_client.feedforward import DEFAULT_WINDOW as FF_DEFAULT_WINDOW
from c5g_client.feedforward import FEEDFORWARD_NAMES
from c5g_client.interpolators import InterpolatorName
from c5g_client.report import (
    RunSummary,
    build_report,
    check_writable,
    write_report,
    write_trajectory,
)
from c5g_client.timer import DEFAULT_SPIN_NS

EXIT_OK = 0
EXIT_FAULT = 1
EXIT_USAGE = 2

_MODALITY_BY_NAME = {
    ModalityName.ABSOLUTE: "CRCOPEN_POS_ABSOLUTE",
    ModalityName.RELATIVE: "CRCOPEN_POS_RELATIVE",
    ModalityName.ADDITIVE: "CRCOPEN_POS_ADDITIVE",
}


class _UsageError(Exception):
    """A bad command line (argparse would print the usage and exit; we return 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="c5g-client",
        description="The LPC: a periodic control loop driving a pybullet Comau Smart5 SiX from "
        "the targets a teleop-server streams.",
    )
    p.add_argument("--host", default="127.0.0.1", help="server address (default 127.0.0.1)")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"server port (default {DEFAULT_PORT})"
    )
    p.add_argument(
        "--period-ms",
        type=float,
        default=2.0,
        choices=ALLOWED_PERIODS_MS,
        metavar="{0.4,2,4,8,16}",
        help="loop period (default 2)",
    )
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run this many seconds (default: until SIGINT/SIGTERM)")  # fmt: skip
    p.add_argument("--report", type=Path, default=None, metavar="FILE",
                   help="write the JSON report here (default: stdout)")  # fmt: skip
    p.add_argument("--trajectory", type=Path, default=None, metavar="FILE",
                   help="write the per-tick CSV here")  # fmt: skip
    p.add_argument("--modality", choices=[m.value for m in ModalityName], default="absolute",
                   help="position modality entered from LISTEN at start (absolute)")  # fmt: skip
    p.add_argument("--interpolator", choices=[i.value for i in InterpolatorName],
                   default="ruckig", help="online interpolator (ruckig)")  # fmt: skip
    p.add_argument("--feedforward", choices=FEEDFORWARD_NAMES, default="none",
                   help="velocity: give Ruckig each target's velocity, estimated from the "
                   "packet stream, so it follows a moving target (none)")  # fmt: skip
    p.add_argument("--feedforward-window", type=int, default=FF_DEFAULT_WINDOW, metavar="N",
                   help="packet intervals the velocity estimate spans "
                   f"({FF_DEFAULT_WINDOW})")  # fmt: skip
    p.add_argument("--feedforward-lead", type=float, default=FF_DEFAULT_LEAD,
                   metavar="INTERVALS",
                   help="aim this many packet intervals ahead along the velocity "
                   f"({FF_DEFAULT_LEAD:g})")  # fmt: skip
    p.add_argument("--feedforward-overshoot-deg", type=float, default=FF_DEFAULT_OVERSHOOT_DEG,
                   metavar="DEG",
                   help="cap the velocity so that a target that stops is overshot by at most "
                   f"this ({FF_DEFAULT_OVERSHOOT_DEG:g})")  # fmt: skip
    p.add_argument("--stale-timeout-ms", type=float, default=DEFAULT_STALE_TIMEOUT_MS,
                   metavar="MS",
                   help="hold after this long without a valid packet (default 200)")  # fmt: skip
    p.add_argument("--fault-after-misses", type=int, default=None, metavar="N",
                   help="timeout fault after N missed cycles in a row (default off)")  # fmt: skip
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=True,
                   help="SCHED_FIFO, mlockall, affinity, cpu_dma_latency (default on)")  # fmt: skip
    p.add_argument("--priority", type=int, default=DEFAULT_PRIORITY, help="SCHED_FIFO priority")
    p.add_argument("--cpu", type=int, default=None, metavar="N", help="pin to this CPU")
    p.add_argument("--no-mlock", dest="mlock", action="store_false", help="do not mlockall")
    p.add_argument("--no-dma-latency", dest="dma_latency", action="store_false",
                   help="do not hold /dev/cpu_dma_latency at 0")  # fmt: skip
    p.add_argument("--gui", action="store_true", help="open the pybullet window")
    p.add_argument("--profile", type=Path, default=None, metavar="FILE",
                   help="robot profile JSON (default: the bundled Smart5 SiX)")  # fmt: skip
    p.add_argument("--tls-ca", type=Path, default=None, metavar="PEM",
                   help="run the link over TLS, trusting this CA file (off)")  # fmt: skip
    p.add_argument("--tls-server-name", default=None, metavar="NAME",
                   help="name to check in the server's certificate (default: --host)")  # fmt: skip
    p.add_argument("--spin-us", type=float, default=DEFAULT_SPIN_NS / 1000.0, metavar="US",
                   help="spin this long before each release instead of sleeping "
                   f"(default {DEFAULT_SPIN_NS / 1000.0:g})")  # fmt: skip
    p.add_argument("--status", action=argparse.BooleanOptionalAction, default=None,
                   help="live status line (default: on when stderr is a terminal)")  # fmt: skip
    return p


def parse_config(argv: Sequence[str] | None) -> ClientConfig:
    """The validated configuration of a command line; `_UsageError` or ConfigError if bad."""
    args = build_parser().parse_args(argv)
    try:
        config = ClientConfig(
            host=args.host,
            port=args.port,
            period_ms=args.period_ms,
            duration_s=args.duration,
            report_path=args.report,
            trajectory_path=args.trajectory,
            modality=args.modality,
            interpolator=args.interpolator,
            feedforward=args.feedforward,
            feedforward_window=args.feedforward_window,
            feedforward_lead=args.feedforward_lead,
            feedforward_overshoot_deg=args.feedforward_overshoot_deg,
            stale_timeout_ms=args.stale_timeout_ms,
            fault_after_misses=args.fault_after_misses,
            realtime=args.realtime,
            priority=args.priority,
            cpu=args.cpu,
            mlock=args.mlock,
            dma_latency=args.dma_latency,
            gui=args.gui,
            profile_path=args.profile,
            tls_ca=args.tls_ca,
            tls_server_name=args.tls_server_name,
            status=args.status,
            spin_us=args.spin_us,
        )
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(x) for x in first["loc"]) or "configuration"
        raise ConfigError(f"{where.replace('_', '-')}: {first['msg']}") from exc
    for path, what in ((config.report_path, "report"), (config.trajectory_path, "trajectory")):
        if path is not None:
            check_writable(path, what)
    return config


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
    from c5g_client.feedforward import with_feedforward
    from c5g_client.interpolators import make_interpolator
    from c5g_client.link import Link
    from c5g_client.loop import ControlLoop, LoopSettings
    from c5g_client.modality import Modality
    from c5g_client.profile import load_profile
    from c5g_client.realtime import RealtimeSettings, realtime_session
    from c5g_client.sim import RobotSim
    from c5g_client.status import StatusLine
    from c5g_client.target import JointTargetStage
    from c5g_client.timer import PeriodicTimer

    profile = load_profile(config.profile_path)
    period_s = config.period_s
    settings = LoopSettings(
        period_ns=config.period_ns,
        stale_timeout_ns=config.stale_timeout_ns,
        duration_ns=round(config.duration_s * 1e9) if config.duration_s is not None else None,
        fault_after_misses=config.fault_after_misses,
        capacity_ticks=config.record_capacity_ticks,
    )
    timer = PeriodicTimer(config.period_ns, spin_ns=config.spin_ns)
    crash: Exception | None = None
    with RobotSim(profile, period_s, gui=config.gui) as sim:
        link = Link(
            config.host,
            config.port,
            tls_ca=config.tls_ca,
            tls_server_hostname=config.tls_server_name,
        )
        try:
            loop = ControlLoop(
                settings=settings,
                clock=timer.clock,
                timer=timer,
                link=link,
                stage=JointTargetStage(profile, Modality(_MODALITY_BY_NAME[config.modality])),
                interpolator=with_feedforward(
                    config.feedforward,
                    make_interpolator(config.interpolator.value, profile, period_s),
                    profile,
                    period_s,
                    window=config.feedforward_window,
                    lead=config.feedforward_lead,
                    overshoot_deg=config.feedforward_overshoot_deg,
                ),
                sim=sim,
            )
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
        finally:
            link.close()
    scheduling = sched.as_dict()
    if not sched.gc_frozen:
        scheduling["gc_frozen"] = True
    summary = loop.summary(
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
        config = parse_config(argv)
    except _UsageError as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ConfigError as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        return run(config)
    except C5GClientError as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
