"""`teleop-faults`'s configuration: one frozen pydantic model, its command line and the keys of
its ``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from teleop_cli.flags import Flag
from teleop_faults.peer import DEFAULT_ACCEPT_TIMEOUT_S, DEFAULT_HOLD_S

DEFAULT_PORT = 5000
"""The port `teleop-server` and `c5g-client` use by default (SPEC section 2)."""


class FaultsConfig(BaseModel):
    """Everything one fault run (or ``--check`` alone) needs."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    scenario: Annotated[str | None, Flag(metavar="SCENARIO")] = Field(
        default=None, description="a scenario file or a bundled name (--list)"
    )
    host: str = Field(default="127.0.0.1", min_length=1, description="listen address")
    port: int = Field(
        default=DEFAULT_PORT, ge=0, le=65535, description="listen port (0: any free port)"
    )
    summary_path: Annotated[Path | None, Flag(name="--summary", metavar="FILE")] = Field(
        default=None,
        description="also write the JSON summary here (without --scenario: the summary --check "
        "reads)",
    )
    check_path: Annotated[Path | None, Flag(name="--check", metavar="REPORT")] = Field(
        default=None,
        description="compare this c5g-client report with what was sent; exit 3 on a mismatch",
    )
    accept_timeout_s: float = Field(
        default=DEFAULT_ACCEPT_TIMEOUT_S,
        gt=0.0,
        description="give up if no client connects within this time",
    )
    hold_s: float = Field(
        default=DEFAULT_HOLD_S,
        gt=0.0,
        description="after the last step, wait at most this long for the client",
    )
    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = Field(
        default="INFO", description="what the log says"
    )
