"""The jitter comparison's configuration (pydantic): what the `c5g-jitter` flags and its
`--config` TOML file set, validated once (the flags are generated from the fields: `teleop_cli`).

Field names are the flags with dashes turned into underscores, but for ``--duration``
(``duration_s``), ``--json`` (``json_path``) and ``--plot`` (``plot_path``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, field_validator

from teleop_cli.flags import Flag

DEFAULT_PERIOD_MS = 2.0
DEFAULT_DURATION_S = 10.0
DEFAULT_PRIORITY = 80  # as cyclictest -p 80 and the client's default


class JitterConfig(BaseModel):
    """Everything a `c5g-jitter` run needs: its flags and its `--config` file."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    period_ms: float = Field(default=DEFAULT_PERIOD_MS, gt=0.0, description="loop period")
    duration_s: Annotated[float, Flag(name="--duration", metavar="S")] = Field(
        default=DEFAULT_DURATION_S, gt=0.0, description="seconds per row"
    )
    json_path: Annotated[Path | None, Flag(name="--json", metavar="FILE")] = Field(
        default=None, description="write the rows as JSON"
    )
    plot_path: Annotated[Path | None, Flag(name="--plot", metavar="FILE.png")] = Field(
        default=None, description="histograms overlaid"
    )
    load: bool = Field(default=False, description="CPU hog on the other core + UDP flood")
    realtime: Annotated[bool, Flag(negatable=True)] = Field(
        default=True, description="SCHED_FIFO, mlockall, affinity, cpu_dma_latency"
    )
    priority: int = Field(default=DEFAULT_PRIORITY, ge=1, le=99, description="SCHED_FIFO priority")
    cpu: int | None = Field(default=None, ge=0, description="pin to this CPU (default: the last)")
    rounds: Annotated[int, Flag(metavar="N")] = Field(
        default=1,
        ge=1,
        description="split each row into N parts run in turn (1: one after the other); on a "
        "shared VM, whose load changes over seconds, N > 1 lets every row see the same machine",
    )
    cyclictest: str = Field(
        default="cyclictest", min_length=1, description="the cyclictest executable"
    )

    @field_validator("cpu")
    @classmethod
    def _cpu_is_ours(cls, cpu: int | None) -> int | None:
        if cpu is not None and cpu not in os.sched_getaffinity(0):
            raise ValueError(f"{cpu} is not one of this process's CPUs")
        return cpu
