"""`c5g-client`: the LPC. Connects to a `teleop-server`, runs the periodic loop into the pybullet
Smart5 SiX and writes the JSON report (and the per-tick CSV on request). It is the runtime's
(`lpc`) with the Comau kit (`c5g_client.kit`): configuration, kit, `lpc.assemble`, `lpc.run`.

    c5g-client [--config FILE.toml] [flags that override it] [--print-config]

Exit status (`lpc.outcome`): 0 the link was up at the end and no fault was raised; 1 a
fault (the C5G timeout after N consecutive missed cycles: the run ends once the robot stands);
2 a usage or configuration error (one line on stderr, before the run starts: bad flags, a bad
configuration file, an unwritable report path, a profile or TLS CA file that does not load); 3
never connected to the server; 4 the link was lost and not back at the end; 5 the run stopped
on an internal error. Every outcome but 0 says so in one stderr line; the report's ``outcome``
and ``notes`` say it too. SIGINT and SIGTERM end the run after the current tick, with the report.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import lpc
from c5g_client.config import ClientConfig
from lpc.outcome import EXIT_FAILED, EXIT_FAULT, EXIT_OK
from lpc.session import client_main, parse_checked
from teleop_cli.errors import EXIT_USAGE
from teleop_cli.model_cli import ModelCommandLine, Parsed

EXIT_FAILURE = EXIT_FAILED
"""A runtime error that is not a fault (one line on stderr); never the usage status."""
__all__ = ["EXIT_FAILURE", "EXIT_FAULT", "EXIT_OK", "EXIT_USAGE", "build_parser", "main", "run"]


PROG = "c5g-client"
COMMAND_LINE = ModelCommandLine(
    ClientConfig,
    prog=PROG,
    description="The LPC: a periodic control loop driving a pybullet Comau Smart5 SiX from "
    "the targets a teleop-server streams. Every flag is a key of the --config file.",
    epilog="Exit status: 0 the link was up at the end and no fault was raised; 1 a fault (the "
    "C5G timeout after --fault-after-misses N missed cycles; the run ends once the robot "
    "stands); 2 a usage or configuration error; 3 never connected to --host:--port; 4 the link "
    "was lost and not back at the end; 5 an internal error. Every status but 0 comes with one "
    "line on stderr; the report's 'outcome' and 'notes' say the same.",
)


def build_parser() -> argparse.ArgumentParser:
    """The client's argument parser (its flags are `ClientConfig`'s fields)."""
    return COMMAND_LINE.build_parser()


def _parse(argv: Sequence[str] | None) -> Parsed[ClientConfig]:
    return parse_checked(COMMAND_LINE, argv)


def parse_config(argv: Sequence[str] | None) -> ClientConfig:
    """The validated configuration of a command line; `UsageError` or `ConfigError` if bad."""
    return _parse(argv).config


def run(config: ClientConfig) -> int:
    """One run of the client with `config`; returns the exit status."""
    # Imported here: pybullet and Ruckig load in a few hundred ms, not needed for --help.
    from c5g_client.kit import ComauKit

    with lpc.assemble(config, ComauKit.from_config(config)) as assembled:
        return lpc.run(assembled, prog=PROG)


def main(argv: Sequence[str] | None = None) -> int:
    return client_main(COMMAND_LINE, run, argv)
