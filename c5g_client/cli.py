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
import sys
from collections.abc import Sequence

from c5g_client.config import ClientConfig, ModalityName
from c5g_client.errors import C5GClientError, ConfigError, ProfileError
from c5g_client.report import (
    RunSummary,
    build_report,
    check_writable,
)
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine, Parsed

EXIT_OK = 0
EXIT_FAULT = 1
EXIT_FAILURE = 1
"""A runtime error that is not a fault (one line on stderr); never the usage status."""

_MODALITY_BY_NAME = {
    ModalityName.ABSOLUTE: "CRCOPEN_POS_ABSOLUTE",
    ModalityName.RELATIVE: "CRCOPEN_POS_RELATIVE",
    ModalityName.ADDITIVE: "CRCOPEN_POS_ADDITIVE",
}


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
    parsed = COMMAND_LINE.parse(argv)
    if not parsed.print_config:
        config = parsed.config
        for path, flag in (
            (config.report_path, "--report"),
            (config.trajectory_path, "--trajectory"),
        ):
            if path is not None:
                check_writable(path, flag)
    return parsed


def parse_config(argv: Sequence[str] | None) -> ClientConfig:
    """The validated configuration of a command line; `UsageError` or `ConfigError` if bad."""
    return _parse(argv).config


def run(config: ClientConfig) -> int:
    """One run of the client with `config`; returns the exit status."""
    # Imported here: pybullet and Ruckig load in a few hundred ms, not needed for --help.
    from c5g_client.interpolators import make_interpolator
    from c5g_client.link import Link
    from c5g_client.loop import ControlLoop
    from c5g_client.modality import Modality
    from c5g_client.profile import load_profile
    from c5g_client.session import run_loop, write_outputs
    from c5g_client.sim import RobotSim
    from c5g_client.summary import summarize
    from c5g_client.target import JointTargetStage
    from c5g_client.timer import PeriodicTimer

    profile = load_profile(config.profile_path)
    period_s = config.period_s
    timer = PeriodicTimer(config.period_ns, spin_ns=config.spin_ns)
    with RobotSim(profile, period_s, gui=config.gui) as sim:
        link = Link(
            config.host,
            config.port,
            tls_ca=config.tls_ca,
            tls_server_hostname=config.tls_server_name,
        )
        try:
            loop = ControlLoop(
                settings=config.loop_settings(),
                clock=timer.clock,
                timer=timer,
                link=link,
                stage=JointTargetStage(profile, Modality(_MODALITY_BY_NAME[config.modality])),
                interpolator=make_interpolator(config.interpolator.value, profile, period_s),
                sim=sim,
            )
            scheduling, crash = run_loop(
                loop,
                realtime=config.realtime_settings(),
                period_s=period_s,
                status=config.status,
                prog="c5g-client",
            )
        finally:
            link.close()
    summary = summarize(
        loop,
        scheduling=scheduling,
        interpolator=config.interpolator.value,
        profile=profile.name,
    )
    report = build_report(summary)
    write_outputs(
        report,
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
    try:
        parsed = _parse(argv)
    except (UsageError, ConfigError) as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if parsed.print_config:
        sys.stdout.write(COMMAND_LINE.as_toml(parsed.config))
        return EXIT_OK
    try:
        return run(parsed.config)
    except (ConfigError, ProfileError) as exc:  # a file or value given that cannot work
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except C5GClientError as exc:
        print(f"c5g-client: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
