"""`nao-client`: the NAO side of the link. Connects to a `teleop-server --robot nao`, runs the
LPC's periodic loop (`lpc.loop`, `lpc.link`, the same report and CSV) at NAO's
period into the pybullet NAO, and writes the JSON report (and the per-tick CSV on request).

    nao-client [--config FILE.toml] [flags that override it] [--print-config]

The link accepts only NAO's modes (``a``, ``w``): a Comau stream is a bad mode and drops the
link. It reads at most one packet a tick, so every packet is applied in turn: with the LPC's
newest-wins rule an ``a`` of the next frame could supersede a ``w`` read in the same tick and lose
a walk command. The CSV's ``target/cmd/meas_1..6`` are the six arm joints of the ``a`` packet,
followed by the walk command in force and the base's pose on the floor (`BASE_COLUMNS`).

Exit status: the LPC's (`lpc.outcome`): 0 the link was up at the end, 2 a usage or
configuration error (one line on stderr, before the run starts), 3 never connected, 4 the link
lost and not back at the end, 5 an internal error.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from lpc.report import build_report
from lpc.session import client_main
from nao_client.config import NaoClientConfig
from protocol import NAO_MODES, PACKET_SIZE
from teleop_cli.model_cli import ModelCommandLine

PROG = "nao-client"
INTERPOLATOR = "constant-speed"

COMMAND_LINE = ModelCommandLine(
    NaoClientConfig,
    prog=PROG,
    description="The NAO side: the LPC's periodic loop driving a pybullet NAO from the arm "
    "and walk packets a teleop-server --robot nao streams. Every flag is a key of the --config "
    "file.",
)


def build_parser() -> argparse.ArgumentParser:
    return COMMAND_LINE.build_parser()


def run(config: NaoClientConfig) -> int:
    """One run with `config`; returns the exit status."""
    from lpc.assembly import loop_settings
    from lpc.link import Link
    from lpc.loop import ControlLoop
    from lpc.session import finish_run, run_loop
    from lpc.summary import summarize
    from lpc.timer import PeriodicTimer
    from nao_client.motion import ConstantSpeedInterpolator
    from nao_client.profile import load_nao_profile
    from nao_client.sim import NaoSim
    from nao_client.target import NaoTargetStage

    profile = load_nao_profile(config.profile_path)
    period_s = config.period_s
    lower, upper = profile.arm_limits_rad()
    timer = PeriodicTimer(config.period_ns, spin_ns=config.spin_ns)
    link = Link(
        config.host,
        config.port,
        tls_ca=config.tls_ca,
        tls_server_hostname=config.tls_server_name,
        modes=NAO_MODES,
        max_bytes_per_tick=PACKET_SIZE,
    )
    try:
        with NaoSim(
            profile, period_s, gui=config.gui, walk_timeout_s=config.walk_timeout_s, link=link
        ) as sim:
            stage = NaoTargetStage(profile, sim)
            loop = ControlLoop(
                settings=loop_settings(config),
                clock=timer.clock,
                timer=timer,
                link=link,
                stage=stage,
                interpolator=ConstantSpeedInterpolator(
                    speed_rad_s=profile.arm_speed_rad_s(),
                    lower_rad=lower,
                    upper_rad=upper,
                    period_s=period_s,
                ),
                sim=sim,
            )
            ran = run_loop(loop, config, now_ns=timer.clock.now_ns, prog=PROG)
            base = sim.base_record()
            nao: dict[str, Any] = {
                "walk_timeouts": sim.walk_timeouts,
                "standing": sim.standing,
                "base_final": {"x_m": sim.x_m, "y_m": sim.y_m, "yaw_rad": sim.yaw_rad},
                "arm_speed_rad_s": [float(v) for v in profile.arm_speed_rad_s()],
            }
    finally:
        link.close()
    summary = summarize(
        loop,
        scheduling=ran.scheduling,
        interpolator=INTERPOLATOR,
        profile=profile.name,
        notes=(ran.verdict.message,),
    )
    report = build_report(summary)
    report["packets"]["walk_rejected"] = stage.walk_rejected
    report["nao"] = nao
    ticks = len(summary.trace)
    columns = {name: column[:ticks] for name, column in base.columns.items()}
    return finish_run(ran, summary, report, config, prog=PROG, extra_columns=columns)


def main(argv: Sequence[str] | None = None) -> int:
    return client_main(COMMAND_LINE, run, argv)
