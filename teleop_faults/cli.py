"""`teleop-faults`: run a fault scenario as the ROS-PC a `c5g-client` connects to.

Prints ``teleop-faults: listening on HOST:PORT`` on stderr once it listens (``--port 0`` picks a
free port), runs the scenario from the first client connect, then keeps the link open and silent
until the client closes it, and prints the JSON summary (what was sent, what the client must have
counted, under the client report's own key names) on stdout, and to ``--summary FILE`` when given.

``--check REPORT.json`` compares a client's report with what was sent, key by key, one line each
on stdout (then the summary goes only to ``--summary``): with ``--scenario``, after the run (the
client writes its report once it has closed the link; the peer waits for it up to ``--hold-s``);
without, against the summary a run wrote to ``--summary FILE``.

Exit status: 0 when the scenario ran to its end and the client closed the link (and, with
``--check``, every count matched); 1 when it did not (interrupted, no client in time, cannot
listen, or with ``--scenario --check`` no report came); 2 for a bad command line or scenario,
or (``--check`` alone) a report or summary that cannot be read (one line on stderr naming the
file); 3 when ``--check`` found a count that differs. SIGINT and SIGTERM stop the run: the
summary of what was sent so far is still printed (exit 1).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.output import write_stdout
from teleop_cli.parser import ArgumentParser
from teleop_cli.signals import interrupt_on_signals, signal_name
from teleop_cli.values import number
from teleop_faults.check import compare, expected_of, load_json, wait_for_report
from teleop_faults.errors import CheckError, FaultsError, PeerError, ScenarioError
from teleop_faults.peer import DEFAULT_ACCEPT_TIMEOUT_S, DEFAULT_HOLD_S, FaultPeer
from teleop_faults.scenario import bundled_names, load_scenario, resolve_scenario

EXIT_OK = 0
EXIT_INCOMPLETE = 1
EXIT_MISMATCH = 3
# The port `teleop-server` and `c5g-client` use by default (SPEC section 2).
DEFAULT_PORT = 5000


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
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
                   help="also write the JSON summary here (without --scenario: the summary "
                   "--check reads)")  # fmt: skip
    p.add_argument("--check", type=Path, default=None, metavar="REPORT",
                   help="compare this c5g-client report with what was sent; exit 3 on a "
                   "mismatch")  # fmt: skip
    p.add_argument("--accept-timeout-s", type=number(gt=0), default=DEFAULT_ACCEPT_TIMEOUT_S,
                   help="give up if no client connects within this time")  # fmt: skip
    p.add_argument("--hold-s", type=number(gt=0), default=DEFAULT_HOLD_S,
                   help="after the last step, wait at most this long for the client")  # fmt: skip
    p.add_argument("--log-level", default="INFO",
                   choices=["DEBUG", "INFO", "WARNING", "ERROR"], help="default INFO")  # fmt: skip
    return p


def _check(report_path: Path, expected: dict[str, int]) -> int:
    """Print the comparison, one line a key; EXIT_OK or EXIT_MISMATCH."""
    checks = compare(load_json(report_path, "report"), expected)
    write_stdout("".join(c.line() + "\n" for c in checks))
    bad = [c.key for c in checks if not c.ok]
    if bad:
        print(f"teleop-faults: {report_path} differs from what was sent: {', '.join(bad)}",
              file=sys.stderr)  # fmt: skip
        return EXIT_MISMATCH
    return EXIT_OK


def _check_only(report_path: Path, summary_path: Path | None) -> int:
    if summary_path is None:
        raise UsageError("--check without --scenario needs --summary FILE (a run's summary)")
    return _check(report_path, expected_of(load_json(summary_path, "summary"), summary_path))


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:  # while starting, before the run's own handling
        print(f"teleop-faults: stopped by {signal_name(exc)} before the run", file=sys.stderr)
        return EXIT_INCOMPLETE
    except SystemExit as exc:  # --help prints and "exits": return instead
        return exc.code if isinstance(exc.code, int) else EXIT_OK


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.list:
            names = bundled_names()
            lines = [f"{n}: {load_scenario(resolve_scenario(n)).description}\n" for n in names]
            write_stdout("".join(lines))
            return EXIT_OK
        if args.scenario is None and args.check is not None:
            return _check_only(args.check, args.summary)
        if args.scenario is None:
            raise UsageError("--scenario is required")
        if not 0 <= args.port <= 65535:
            raise UsageError(f"--port {args.port} is not a TCP port")
        path = resolve_scenario(args.scenario)
        scenario = load_scenario(path)
    except (UsageError, ScenarioError, CheckError) as exc:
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
    error: FaultsError | None = None
    started_s = time.time()
    with interrupt_on_signals():
        try:
            print(f"teleop-faults: listening on {args.host}:{peer.port}", file=sys.stderr,
                  flush=True)  # fmt: skip
            summary = peer.run()
        except FaultsError as exc:
            error = exc
            summary = peer.summary()
        except KeyboardInterrupt as exc:  # before or after the run's own handling of it
            peer.close()
            summary = peer.summary()
            print(f"teleop-faults: stopped by {signal_name(exc)}", file=sys.stderr)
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
    if args.check is None:
        write_stdout(text)
    if not summary["completed"] or error is not None:
        return EXIT_INCOMPLETE
    if args.check is None:
        return EXIT_OK
    try:
        with interrupt_on_signals():
            wait_for_report(args.check, newer_than_s=started_s, timeout_s=args.hold_s)
        return _check(args.check, summary["expected"])
    except CheckError as exc:
        print(f"teleop-faults: error: {exc}", file=sys.stderr)
        return EXIT_INCOMPLETE
    except KeyboardInterrupt as exc:
        print(f"teleop-faults: stopped by {signal_name(exc)} before the report", file=sys.stderr)
        return EXIT_INCOMPLETE
