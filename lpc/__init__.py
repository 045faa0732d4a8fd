"""The LPC runtime: one real-time control loop for any robot, run through a small kit interface.

- `assemble(config, robot)` (`lpc.assembly`): the composition root, the one place a loop is
  built, from one configuration (`lpc.config.LoopClientConfig`) and one robot kit
  (`lpc.kit.RobotKit`);
- `run(assembled, prog=...)` (`lpc.session`): the run as every client runs it, to its report,
  CSV and exit status.

The runtime imports no robot: the Comau's kit is `c5g_client`, the NAO's `nao_client`
(docs/architecture.md).
"""

from lpc.assembly import Assembled, assemble
from lpc.kit import LinkPolicy, Period, RobotDescription, RobotKit, RunExtras, ShadowParts
from lpc.parts import LoopParts
from lpc.session import run

__all__ = [
    "Assembled",
    "LinkPolicy",
    "LoopParts",
    "Period",
    "RobotDescription",
    "RobotKit",
    "RunExtras",
    "ShadowParts",
    "assemble",
    "run",
]
