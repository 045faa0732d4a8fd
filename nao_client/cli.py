"""`nao-client`: the NAO side of the link. Connects to a `teleop-server --robot nao`, runs the
LPC's periodic loop at NAO's period into the pybullet NAO, and writes the JSON report (and the
per-tick CSV on request). It is the runtime's (`lpc`: the loop, the link, the dry tick, the state
stream of ``--state-port``, the same report and CSV) with the NAO kit (`nao_client.kit`):
configuration, kit, `lpc.assemble`, `lpc.run`.

    nao-client [--config FILE.toml] [flags that override it] [--print-config]

The link accepts only NAO's modes (``a``, ``w``): a Comau stream is a bad mode and drops the
link. It reads at most one packet a tick, so every packet is applied in turn: with the LPC's
newest-wins rule an ``a`` of the next frame could supersede a ``w`` read in the same tick and lose
a walk command. The CSV's ``target/cmd/meas_1..6`` are the six arm joints of the ``a`` packet,
followed by the walk command in force and the base's pose on the floor
(`nao_client.sim.WALK_COLUMNS`). The state stream's six joints are the same six arm joints; its
messages are version 2, which adds the floating base (the floor point, heading and posture:
docs/wire-format.md).

Exit status: the LPC's (`lpc.outcome`): 0 the link was up at the end, 2 a usage or
configuration error (one line on stderr, before the run starts), 3 never connected, 4 the link
lost and not back at the end, 5 an internal error.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import lpc
from lpc.session import client_main
from nao_client.config import NaoClientConfig
from teleop_cli.model_cli import ModelCommandLine

PROG = "nao-client"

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
    # Imported here: pybullet loads in a few hundred ms, not needed for --help.
    from nao_client.kit import NaoKit

    with lpc.assemble(config, NaoKit.from_config(config)) as assembled:
        return lpc.run(assembled, prog=PROG)


def main(argv: Sequence[str] | None = None) -> int:
    return client_main(COMMAND_LINE, run, argv)
