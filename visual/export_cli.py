"""`teleop-export`: a run folder to an MCAP file of ROS 2 messages (topics in `visual.mcap_export`).

    teleop-export RUN_DIR --mcap FILE [--arm {left,right}]

The robot is the run's (the client's report names it: the Comau, or the NAO with its posture and
its walk in ``/tf``).

Exit codes: 0 written; 1 a run file is missing or bad, or FILE cannot be written; 2 usage.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.parser import ArgumentParser
from visual.errors import VisualError

EXIT_OK = 0
EXIT_FAILURE = 1


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="teleop-export", description="Convert a run folder to MCAP (ROS 2, CDR)."
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR")
    p.add_argument("--mcap", type=Path, required=True, metavar="FILE", help="the .mcap to write")
    p.add_argument(
        "--arm", choices=("left", "right"), default="left", help="the operator's driving arm (left)"
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-export`; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except UsageError as exc:
        print(f"teleop-export: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    from visual.mcap_export import export_mcap
    from visual.run_files import load_run

    try:
        counts = export_mcap(load_run(args.run_dir), args.mcap, arm=args.arm)
    except VisualError as exc:
        print(f"teleop-export: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    listed = ", ".join(f"{topic} {count}" for topic, count in counts.items())
    print(f"teleop-export: {args.mcap}: {listed}")
    return EXIT_OK
