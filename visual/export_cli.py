"""`teleop-export`: a run folder to an MCAP file of ROS 2 messages (topics in `visual.mcap_export`).

    teleop-export RUN_DIR --mcap FILE [--arm {left,right}]
    teleop-export --config FILE.toml [flags that override it] [--print-config]

The robot is the run's (the client's report names it: the Comau, or the NAO with its posture and
its walk in ``/tf``).

Exit codes: 0 written; 1 a run file is missing or bad, or FILE cannot be written; 2 usage.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from teleop_cli.model_cli import ModelCommandLine
from visual.errors import VisualError
from visual.export_config import ExportConfig

EXIT_OK = 0
EXIT_FAILURE = 1

COMMAND_LINE = ModelCommandLine(
    ExportConfig,
    prog="teleop-export",
    description="Convert a run folder to MCAP (ROS 2, CDR). Every flag and RUN_DIR is a key of "
    "the --config file.",
)


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-export`; returns the exit code."""
    parsed = COMMAND_LINE.parse_or_status(argv)
    if isinstance(parsed, int):
        return parsed
    config = parsed.config
    from visual.mcap_export import export_mcap
    from visual.run_files import load_run

    try:
        counts = export_mcap(load_run(config.run_dir), config.mcap_path, arm=config.arm)
    except VisualError as exc:
        print(f"teleop-export: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    listed = ", ".join(f"{topic} {count}" for topic, count in counts.items())
    print(f"teleop-export: {config.mcap_path}: {listed}")
    return EXIT_OK
