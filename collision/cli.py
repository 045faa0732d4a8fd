"""`c5g-collision`: the collision-avoidance monitor (thesis 5.2.2, eq. 5.1).

    c5g-collision --scene FILE --client HOST:PORT [--d-min-m 0.05] [--d-max-m 0.30]
        [--rate-hz 50] [--state-rate-hz 100] [--rise-pct-per-s 100] [--profile FILE]
        [--report FILE] [--duration S] [--connect-timeout-s 10] [--status/--no-status]
    c5g-collision --config FILE.toml [flags that override it] [--print-config]

Exit status: 0 after a normal end (the client's stream ended, the duration, SIGINT/SIGTERM);
1 when the client cannot be reached or its stream is not a state stream; 2 for a usage or
configuration error (bad flags, a scene or profile that does not load, an unwritable report).
One line on stderr says what went wrong.
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
from collections.abc import Iterator, Sequence
from types import FrameType

from collision.config import MonitorConfig
from collision.errors import CollisionError, MonitorError
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name

EXIT_OK = 0
EXIT_FAILURE = 1
__all__ = ["EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "MonitorConfig", "main", "run"]
# The live line is redrawn at most this often.
STATUS_EVERY_S = 0.2
ROBOT = "comau"
"""The robot the monitor watches (`kits.describe`): the Comau of `c5g-client`, from ``--profile``
(its URDF, joints and limits). A walking robot's base is not in the monitor's world."""

COMMAND_LINE = ModelCommandLine(
    MonitorConfig,
    prog="c5g-collision",
    description="Collision-avoidance monitor: reads a c5g-client's state stream, computes "
    "the robot's distance to the scene's obstacles and sends the speed override of "
    "thesis eq. 5.1. Every flag is a key of the --config file.",
)


def _check_report(config: MonitorConfig) -> MonitorConfig:
    """`config`, once its report can be written: a run is never lost to a path at its end."""
    if config.report_path is not None and not config.report_path.parent.is_dir():
        raise UsageError(f"--report: {config.report_path.parent} is not a directory")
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

    parsed = COMMAND_LINE.parse_or_status(argv, see_help=False)
    if isinstance(parsed, int):
        return parsed
    try:
        # Until the monitor's own handlers are in (the connect): a signal stops the start.
        with interrupt_on_signals():
            return run(_check_report(parsed.config))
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
