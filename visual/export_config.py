"""`teleop-export`'s configuration: one frozen pydantic model, its command line and the keys of
its ``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from teleop_cli.flags import Flag
from visual.run_config import RunFolderConfig


class ExportConfig(RunFolderConfig):
    """Everything one export needs."""

    mcap_path: Annotated[Path, Flag(name="--mcap", metavar="FILE")] = Field(
        description="the .mcap to write"
    )
    arm: Literal["left", "right"] = Field(default="left", description="the operator's driving arm")
