"""`teleop-export`'s configuration: one frozen pydantic model, its command line and the keys of
its ``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from teleop_cli.flags import Flag


class ExportConfig(BaseModel):
    """Everything one export needs."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    run_dir: Annotated[Path, Flag(positional=True, metavar="RUN_DIR")] = Field(
        description="the run folder (the client's trajectory.csv and report, the server's "
        "frames.jsonl)"
    )
    mcap_path: Annotated[Path, Flag(name="--mcap", metavar="FILE")] = Field(
        description="the .mcap to write"
    )
    arm: Literal["left", "right"] = Field(default="left", description="the operator's driving arm")
