"""`c5g-client`: the LPC. Connects to a `teleop-server`, runs the periodic loop into the pybullet
Smart5 SiX and writes the JSON report (and the per-tick CSV on request).

    c5g-client [--config FILE.toml] [flags that override it] [--print-config]

Exit status: 0 after a normal run, 1 when a fault was raised during the run (the C5G timeout
after consecutive misses) or the run failed, 2 for a usage or configuration error only (one line
on stderr, before the run starts: bad flags, a bad configuration file, an unwritable report path,
a profile or TLS CA file that does not load).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from c5g_client.config import ClientConfig
from c5g_client.report import RunSummary, build_report
from c5g_client.session import client_main, parse_checked
from teleop_cli.errors import EXIT_USAGE as EXIT_USAGE
from teleop_cli.model_cli import ModelCommandLine, Parsed

EXIT_OK = 0
EXIT_FAULT = 1
EXIT_FAILURE = 1
"""A runtime error that is not a fault (one line on stderr); never the usage status."""


COMMAND_LINE = ModelCommandLine(
    ClientConfig,
    prog="c5g-client",
    description="The LPC: a periodic control loop driving a pybullet Comau Smart5 SiX from "
    "the targets a teleop-server streams. Every flag is a key of the --config file.",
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
    from c5g_client.assembly import open_loop
    from c5g_client.session import run_loop, write_outputs
    from c5g_client.summary import summarize

    with open_loop(config) as assembled:
        loop, profile = assembled.loop, assembled.parts.profile
        scheduling, crash = run_loop(
            loop,
            realtime=config.realtime_settings(),
            period_s=config.period_s,
            status=config.status,
            prog="c5g-client",
        )
    summary = summarize(
        loop,
        scheduling=scheduling,
        interpolator=config.interpolator.value,
        profile=profile.name,
    )
    write_outputs(
        build_report(summary),
        summary,
        report_path=config.report_path,
        trajectory_path=config.trajectory_path,
    )
    if crash is not None:
        raise crash
    return exit_status(summary)


def exit_status(summary: RunSummary) -> int:
    """1 when the run raised a fault (the C5G would need a reset), else 0."""
    return EXIT_FAULT if summary.faults else EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    return client_main(COMMAND_LINE, run, argv)
