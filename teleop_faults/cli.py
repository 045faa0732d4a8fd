"""`teleop-faults`: run a fault scenario as the ROS-PC a `c5g-client` connects to.

Prints ``teleop-faults: listening on HOST:PORT`` on stderr once it listens (``--port 0`` picks a
free port), runs the scenario from the first client connect, then keeps the link open and silent
until the client closes it, and prints the JSON summary (what was sent, what the client must have
counted) on stdout, and to ``--summary FILE`` when given.

Exit status: 0 when the scenario ran to its end and the client closed the link, 1 when it did not
(interrupted, no client in time, cannot listen), 2 for a bad command line or scenario (one line on
stderr naming the file and the field).
"""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from types import FrameType
from typing import NoReturn

from teleop_faults.errors import FaultsError, PeerError, ScenarioError
from teleop_faults.peer import DEFAULT_ACCEPT_TIMEOUT_S, DEFAULT_HOLD_S, FaultPeer
from teleop_faults.scenario import bundled_names, load_scenario, resolve_scenario

EXIT_OK = 0
EXIT_INCOMPLETE = 1
EXIT_USAGE = 2
# The port `teleop-server` and `c5g-client` use by default (SPEC section 2).
DEFAULT_PORT = 5000


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="teleop-faults",
        description="A scripted ROS-PC: runs a fault scenario against the c5g-client that "
        "connects, and prints what it sent.",
    )
    names = ", ".join(bundled_names())
    p.add_argument("--scenario", default=None, metavar="SCENARIO",
                   help=f"a scenario file or a bundled name: {names}")  # fmt: skip
    p.add_argument("--list", action="store_true", help="list the bundled scenarios and exit")
    p.add_argument("--host", default="127.0.0.1", help="listen address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT,
                   help=f"listen port (default {DEFAULT_PORT}; 0: any free port)")  # fmt: skip
    p.add_argument("--summary", type=Path, default=None, metavar="FILE",
                   help="also write the JSON summary here")  # fmt: skip
    p.add_argument("--accept-timeout-s", type=float, default=DEFAULT_ACCEPT_TIMEOUT_S,
                   help="give up if no client connects within this time")  # fmt: skip
    p.add_argument("--hold-s", type=float, default=DEFAULT_HOLD_S,
                   help="after the last step, wait at most this long for the client")  # fmt: skip
    p.add_argument("--log-level", default="INFO",
                   choices=["DEBUG", "INFO", "WARNING", "ERROR"], help="default INFO")  # fmt: skip
    return p


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.list:
            for name in bundled_names():
                print(f"{name}: {load_scenario(resolve_scenario(name)).description}")
            return EXIT_OK
        if args.scenario is None:
            raise _UsageError("--scenario is required")
        if not 0 <= args.port <= 65535:
            raise _UsageError(f"--port {args.port} is not a TCP port")
        if not (args.accept_timeout_s > 0 and args.hold_s > 0):
            raise _UsageError("--accept-timeout-s and --hold-s must be positive")
        path = resolve_scenario(args.scenario)
        scenario = load_scenario(path)
    except (_UsageError, ScenarioError) as exc:
        print(f"teleop-faults: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    logging.basicConfig(
        level=args.log_level, format="teleop-faults: %(message)s", stream=sys.stderr
    )
    try:
        peer = FaultPeer(
            scenario,
            args.host,
            args.port,
            name=path.stem,
            accept_timeout_s=args.accept_timeout_s,
            hold_s=args.hold_s,
        )
    except PeerError as exc:
        print(f"teleop-faults: error: {exc}", file=sys.stderr)
        return EXIT_INCOMPLETE
    # SIGTERM stops the run like Ctrl-C: the summary is still printed. Installed before the
    # "listening" line, so that whoever waits for that line may signal at once.
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    error: FaultsError | None = None
    try:
        print(f"teleop-faults: listening on {args.host}:{peer.port}", file=sys.stderr, flush=True)
        summary = peer.run()
    except FaultsError as exc:
        error = exc
        summary = peer.summary()
    except KeyboardInterrupt:  # before or after the run's own handling of it
        peer.close()
        summary = peer.summary()
    finally:
        signal.signal(signal.SIGTERM, previous)
    if error is not None:
        summary["error"] = str(error)
        print(f"teleop-faults: error: {error}", file=sys.stderr)
    logging.getLogger(__name__).info(
        "sent %d packets %s, %d partial bytes, %d connections",
        summary["packets_sent"],
        summary["sent"],
        summary["partial_bytes_sent"],
        summary["connections"],
    )
    text = json.dumps(summary, indent=2) + "\n"
    if args.summary is not None:
        try:
            args.summary.write_text(text, encoding="utf-8")
        except OSError as exc:
            print(f"teleop-faults: error: cannot write {args.summary}: {exc}", file=sys.stderr)
            return EXIT_INCOMPLETE
    sys.stdout.write(text)
    return EXIT_OK if summary["completed"] and error is None else EXIT_INCOMPLETE
