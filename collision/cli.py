"""`c5g-collision`: the collision-avoidance monitor (thesis 5.2.2, eq. 5.1).

    c5g-collision --scene FILE --client HOST:PORT [--d-min-m 0.05] [--d-max-m 0.30]
        [--rate-hz 50] [--state-rate-hz 100] [--rise-pct-per-s 100] [--profile FILE]
        [--report FILE] [--duration S] [--connect-timeout-s 10] [--status/--no-status]

Exit status: 0 after a normal end (the client's stream ended, the duration, SIGINT/SIGTERM);
1 when the client cannot be reached or its stream is not a state stream; 2 for a usage or
configuration error (bad flags, a scene or profile that does not load, an unwritable report).
One line on stderr says what went wrong.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import NoReturn

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from collision.errors import CollisionError, MonitorError
from collision.law import DEFAULT_RISE_PCT_PER_S
from collision.scene import BUNDLED_SCENE
from teleop_cli.errors import UsageError
from teleop_cli.parser import ArgumentParser
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
# The live line is redrawn at most this often.
STATUS_EVERY_S = 0.2
ROBOT = "comau"
"""The robot the monitor watches (`kits.describe`): the Comau of `c5g-client`, from ``--profile``
(its URDF, joints and limits). A walking robot's base is not in the monitor's world."""


class MonitorConfig(BaseModel):
    """Validated configuration of one monitor run."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    scene_path: Path = BUNDLED_SCENE
    host: str = Field(min_length=1)
    port: int = Field(ge=1, le=65535)
    d_min_m: float = Field(default=0.05, ge=0.0, allow_inf_nan=False)
    d_max_m: float = Field(default=0.30, gt=0.0, allow_inf_nan=False)
    rate_hz: float = Field(default=50.0, gt=0.0, le=1000.0)
    state_rate_hz: float = Field(default=100.0, gt=0.0, le=10000.0)
    rise_pct_per_s: float = Field(default=DEFAULT_RISE_PCT_PER_S, gt=0.0, allow_inf_nan=False)
    profile_path: Path | None = None
    report_path: Path | None = None
    duration_s: float | None = Field(default=None, gt=0.0)
    connect_timeout_s: float = Field(default=10.0, ge=0.0)
    status: bool | None = None

    @model_validator(mode="after")
    def _d_min_below_d_max(self) -> MonitorConfig:
        if self.d_min_m >= self.d_max_m:
            raise ValueError(f"d-min {self.d_min_m:g} m must be below d-max {self.d_max_m:g} m")
        return self


class _Parser(ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="c5g-collision",
        description="Collision-avoidance monitor: reads a c5g-client's state stream, computes "
        "the robot's distance to the scene's obstacles and sends the speed override of "
        "thesis eq. 5.1.",
    )
    p.add_argument("--scene", type=Path, default=BUNDLED_SCENE, metavar="FILE",
                   help="scene JSON (default: the bundled table and pillar)")  # fmt: skip
    p.add_argument("--client", required=True, metavar="HOST:PORT",
                   help="the client's state stream (c5g-client --state-port)")  # fmt: skip
    p.add_argument("--d-min-m", type=float, default=0.05, help="stop distance (0.05 m)")
    p.add_argument("--d-max-m", type=float, default=0.30, help="slow-down distance (0.30 m)")
    p.add_argument("--rate-hz", type=float, default=50.0, help="monitor cycles per second (50)")
    p.add_argument("--state-rate-hz", type=float, default=100.0,
                   help="the client's --state-rate-hz, for the look-ahead (100)")  # fmt: skip
    p.add_argument("--rise-pct-per-s", type=float, default=DEFAULT_RISE_PCT_PER_S,
                   help="how fast the override rises back when moving away (100 %%/s)")  # fmt: skip
    p.add_argument("--profile", type=Path, default=None, metavar="FILE",
                   help="the client's robot profile JSON (default: the Smart5 SiX)")  # fmt: skip
    p.add_argument("--report", type=Path, default=None, metavar="FILE",
                   help="write the JSON summary here")  # fmt: skip
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after this many seconds (default: when the stream ends)")  # fmt: skip
    p.add_argument("--connect-timeout-s", type=float, default=10.0,
                   help="keep trying to connect this long (10)")  # fmt: skip
    p.add_argument("--status", action=argparse.BooleanOptionalAction, default=None,
                   help="live line (default: on when stderr is a terminal)")  # fmt: skip
    return p


def parse_config(argv: Sequence[str] | None) -> MonitorConfig:
    args = build_parser().parse_args(argv)
    host, sep, port = str(args.client).rpartition(":")
    if not sep or not host or not port.isdigit():
        raise UsageError(f"--client must be HOST:PORT, got {args.client!r}")
    try:
        config = MonitorConfig(
            scene_path=args.scene,
            host=host.strip("[]"),
            port=int(port),
            d_min_m=args.d_min_m,
            d_max_m=args.d_max_m,
            rate_hz=args.rate_hz,
            state_rate_hz=args.state_rate_hz,
            rise_pct_per_s=args.rise_pct_per_s,
            profile_path=args.profile,
            report_path=args.report,
            duration_s=args.duration,
            connect_timeout_s=args.connect_timeout_s,
            status=args.status,
        )
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(x) for x in first["loc"]).replace("_", "-") or "configuration"
        raise UsageError(f"{where}: {first['msg']}") from exc
    if config.report_path is not None and not config.report_path.parent.is_dir():
        raise UsageError(f"report: {config.report_path.parent} is not a directory")
    return config


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[list[bool]]:
    flag = [False]

    def handler(signum: int, frame: FrameType | None) -> None:
        flag[0] = True

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def run(config: MonitorConfig) -> int:
    import time

    from collision.distance import CollisionWorld
    from collision.law import LawSettings
    from collision.lookahead import LookAhead, latency_s
    from collision.monitor import CycleResult, MonitorRun, OverrideMonitor, connect, run_monitor
    from collision.scene import load_scene
    from kits import describe
    from lpc.errors import ProfileError

    scene = load_scene(config.scene_path)
    try:
        robot = describe(ROBOT, config.profile_path)
    except ProfileError as exc:
        raise UsageError(str(exc)) from exc
    latency = latency_s(config.rate_hz, config.state_rate_hz)
    settings = LawSettings(
        d_min_m=config.d_min_m, d_max_m=config.d_max_m, rise_pct_per_s=config.rise_pct_per_s
    )
    record = MonitorRun(
        d_min_m=config.d_min_m, d_max_m=config.d_max_m, rate_hz=config.rate_hz, latency_s=latency
    )
    show = sys.stderr.isatty() if config.status is None else config.status
    last_shown = [0.0]

    def live(result: CycleResult) -> None:
        now = time.monotonic()
        if now - last_shown[0] < STATUS_EVERY_S:
            return
        last_shown[0] = now
        near = result.nearest
        where = f"{near.link}/{near.obstacle}" if near.link else "nothing within d-max"
        d = f"{near.distance_m:6.3f} m" if near.link else "  >d-max"
        sys.stderr.write(
            f"\rc5g-collision  d {d}  look-ahead {result.lookahead_m:6.3f} m  "
            f"override {result.override_pct:5.1f} %  {where:<24}"
        )
        sys.stderr.flush()

    try:
        world = CollisionWorld(robot, scene, d_max_m=config.d_max_m)
    except ProfileError as exc:
        raise UsageError(str(exc)) from exc
    with world:
        monitor = OverrideMonitor(world, LookAhead(robot, latency), settings)
        sock = connect(config.host, config.port, config.connect_timeout_s)
        print(f"c5g-collision: connected to {config.host}:{config.port}", file=sys.stderr)
        sys.stderr.flush()
        with sock, _stop_on_signals() as stop:
            try:
                run_monitor(
                    sock, monitor, record,
                    rate_hz=config.rate_hz, duration_s=config.duration_s,
                    should_stop=lambda: stop[0], on_cycle=live if show else None,
                )  # fmt: skip
            finally:
                if show:
                    sys.stderr.write("\n")
                if config.report_path is not None:
                    config.report_path.write_text(
                        json.dumps(record.as_dict(), indent=2) + "\n", encoding="utf-8"
                    )
        if stop[0]:
            print(f"c5g-collision: stopped by a signal after {record.as_dict()['cycles']} cycles",
                  file=sys.stderr)  # fmt: skip
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    from collision.errors import SceneError

    try:
        # Until the monitor's own handlers are in (the connect): a signal stops the start.
        with interrupt_on_signals():
            return run(parse_config(argv))
    except KeyboardInterrupt as exc:
        print(f"c5g-collision: stopped by {signal_name(exc)} before the monitor ran",
              file=sys.stderr)  # fmt: skip
        return interrupted_status(exc)
    except (UsageError, SceneError) as exc:
        print(f"c5g-collision: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except MonitorError as exc:
        print(f"c5g-collision: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except CollisionError as exc:  # pragma: no cover - every subclass is handled above
        print(f"c5g-collision: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except SystemExit as exc:  # --help prints and "exits": return instead
        return exc.code if isinstance(exc.code, int) else EXIT_OK
