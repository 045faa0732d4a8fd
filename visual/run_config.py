"""What every configuration of a tool that reads a run folder starts with: the folder itself,
given as ``RUN_DIR`` (positional) or as ``run_dir`` in the ``--config`` file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from teleop_cli.flags import Flag


class RunFolderConfig(BaseModel):
    """The base of `teleop-render`'s and `teleop-export`'s configurations."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    run_dir: Annotated[Path, Flag(positional=True, metavar="RUN_DIR")] = Field(
        description="the run folder (the client's trajectory.csv and report, the server's "
        "frames.jsonl)"
    )
