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

import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.output import write_stdout
from teleop_cli.signals import interrupt_on_signals, signal_name
from teleop_faults.check import compare, expected_of, load_json, wait_for_report
from teleop_faults.config import DEFAULT_PORT, FaultsConfig
from teleop_faults.errors import CheckError, FaultsError, PeerError, ScenarioError
from teleop_faults.peer import FaultPeer
from teleop_faults.scenario import bundled_names, load_scenario, resolve_scenario

EXIT_OK = 0
EXIT_INCOMPLETE = 1
EXIT_MISMATCH = 3
LIST = "--list"
__all__ = ["DEFAULT_PORT", "EXIT_INCOMPLETE", "EXIT_MISMATCH", "EXIT_OK", "EXIT_USAGE", "main"]

COMMAND_LINE = ModelCommandLine(
    FaultsConfig,
    prog="teleop-faults",
    description="A scripted ROS-PC: runs a fault scenario against the c5g-client that "
    "connects, and prints what it sent. Every flag is a key of the --config file.",
    epilog=f"Bundled scenarios: {', '.join(bundled_names())}.",
    switches={LIST: "list the bundled scenarios and exit"},
)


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


def _main(argv: Sequence[str] | None) -> int:
    parsed = COMMAND_LINE.parse_or_status(argv, see_help=False)
    if isinstance(parsed, int):
        return parsed
    config = parsed.config
    try:
        if LIST in parsed.switches:
            names = bundled_names()
            lines = [f"{n}: {load_scenario(resolve_scenario(n)).description}\n" for n in names]
            write_stdout("".join(lines))
            return EXIT_OK
        if config.scenario is None and config.check_path is not None:
            return _check_only(config.check_path, config.summary_path)
        if config.scenario is None:
            raise UsageError("--scenario is required")
        path = resolve_scenario(config.scenario)
        scenario = load_scenario(path)
    except (UsageError, ScenarioError, CheckError) as exc:
        print(f"teleop-faults: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    logging.basicConfig(
        level=config.log_level, format="teleop-faults: %(message)s", stream=sys.stderr
    )
    try:
        peer = FaultPeer(
            scenario,
            config.host,
            config.port,
            name=path.stem,
            accept_timeout_s=config.accept_timeout_s,
            hold_s=config.hold_s,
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
            print(f"teleop-faults: listening on {config.host}:{peer.port}", file=sys.stderr,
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
    if config.summary_path is not None:
        try:
            config.summary_path.write_text(text, encoding="utf-8")
        except OSError as exc:
            print(
                f"teleop-faults: error: cannot write {config.summary_path}: {exc}", file=sys.stderr
            )
            return EXIT_INCOMPLETE
    if config.check_path is None:
        write_stdout(text)
    if not summary["completed"] or error is not None:
        return EXIT_INCOMPLETE
    if config.check_path is None:
        return EXIT_OK
    try:
        with interrupt_on_signals():
            wait_for_report(config.check_path, newer_than_s=started_s, timeout_s=config.hold_s)
        return _check(config.check_path, summary["expected"])
    except CheckError as exc:
        print(f"teleop-faults: error: {exc}", file=sys.stderr)
        return EXIT_INCOMPLETE
    except KeyboardInterrupt as exc:
        print(f"teleop-faults: stopped by {signal_name(exc)} before the report", file=sys.stderr)
        return EXIT_INCOMPLETE
