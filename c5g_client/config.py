"""The client's configuration (pydantic): what the `c5g-client` flags set, validated once.

Every value has its unit in its name. The loop reads the derived integer nanoseconds
(`period_ns`, `stale_timeout_ns`) so that no float arithmetic happens in a tick.
"""

from __future__ import annotations

import enum
import math
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from c5g_client.feedforward import DEFAULT_LEAD as FF_DEFAULT_LEAD
from c5g_client.feedforward import DEFAULT_OVERSHOOT_DEG as FF_DEFAULT_OVERSHOOT_DEG
from c5g_client.feedforward import DEFAULT_WINDOW as FF_DEFAULT_WINDOW
from c5g_client.interpolators.protocol import InterpolatorName
from c5g_client.timer import DEFAULT_SPIN_NS

# The periods the C5G Open (eORL) allows for the external PC callback, in milliseconds.
ALLOWED_PERIODS_MS = (0.4, 2.0, 4.0, 8.0, 16.0)
# SPEC section 6: no valid packet for this long and the target becomes a smooth stop.
DEFAULT_STALE_TIMEOUT_MS = 200.0
# The server's default port (teleop-server --port).
DEFAULT_PORT = 5000
# SCHED_FIFO priority when none is given: the one cyclictest is run with for the reference figures.
DEFAULT_PRIORITY = 80
# Without --duration the record grows by chunks of this many ticks (~210 kB). A chunk is made
# after the end of a tick's timed part and takes ~0.1 ms here, well inside the slack of even the
# 0.4 ms period; one chunk of 10 minutes at 2 ms (300,000 ticks, 60 MB) took 52 ms: 25 periods
# without a command.
GROWTH_CHUNK_TICKS = 1024


class ModalityName(enum.StrEnum):
    """The `--modality` choice: the C5G position modality entered from LISTEN at start."""

    ABSOLUTE = "absolute"
    RELATIVE = "relative"
    ADDITIVE = "additive"


class ClientConfig(BaseModel):
    """Validated configuration of one client run."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    host: str = Field(default="127.0.0.1", min_length=1)
    port: int = Field(default=DEFAULT_PORT, ge=1, le=65535)
    period_ms: float = 2.0
    duration_s: float | None = Field(default=None, gt=0.0)
    report_path: Path | None = None
    trajectory_path: Path | None = None
    modality: ModalityName = ModalityName.ABSOLUTE
    interpolator: InterpolatorName = InterpolatorName.RUCKIG
    stale_timeout_ms: float = Field(default=DEFAULT_STALE_TIMEOUT_MS, gt=0.0)
    fault_after_misses: int | None = Field(default=None, ge=1)
    realtime: bool = True
    priority: int = Field(default=DEFAULT_PRIORITY, ge=1, le=99)
    cpu: int | None = Field(default=None, ge=0)
    mlock: bool = True
    dma_latency: bool = True
    gui: bool = False
    profile_path: Path | None = None
    tls_ca: Path | None = None
    """CA file that signs the server's TLS certificate: the link runs over TLS (off by default,
    as the real LPC speaks plain TCP)."""
    tls_server_name: str | None = None
    """The name checked against the server's certificate (default: `host`)."""
    status: bool | None = None
    """Live status line: None = on when stderr is a terminal."""
    feedforward: Literal["none", "velocity"] = "none"
    """Velocity feed-forward into Ruckig (`c5g_client.feedforward`)."""
    feedforward_window: int = Field(default=FF_DEFAULT_WINDOW, ge=1, le=1000)
    feedforward_lead: float = Field(default=FF_DEFAULT_LEAD, ge=0.0, le=1000.0, allow_inf_nan=False)
    feedforward_overshoot_deg: float = Field(
        default=FF_DEFAULT_OVERSHOOT_DEG, gt=0.0, le=360.0, allow_inf_nan=False
    )
    spin_us: float = Field(default=DEFAULT_SPIN_NS / 1000.0, ge=0.0)
    """The last part of each wait spent spinning instead of sleeping (`PeriodicTimer`)."""

    @field_validator("period_ms")
    @classmethod
    def _period_is_allowed(cls, value: float) -> float:
        if not any(abs(value - allowed) < 1e-9 for allowed in ALLOWED_PERIODS_MS):
            allowed = ", ".join(f"{p:g}" for p in ALLOWED_PERIODS_MS)
            raise ValueError(f"period {value:g} ms is not one the C5G allows ({allowed})")
        return value

    @model_validator(mode="after")
    def _feedforward_needs_ruckig(self) -> ClientConfig:
        if self.feedforward != "none" and self.interpolator is not InterpolatorName.RUCKIG:
            raise ValueError("--feedforward velocity needs --interpolator ruckig")
        return self

    @model_validator(mode="after")
    def _spin_shorter_than_the_period(self) -> ClientConfig:
        if self.spin_us * 1000.0 >= self.period_ms * 1_000_000.0:
            raise ValueError(f"spin {self.spin_us:g} us must be shorter than the period")
        return self

    @property
    def spin_ns(self) -> int:
        return round(self.spin_us * 1000.0)

    @property
    def period_s(self) -> float:
        return self.period_ms / 1000.0

    @property
    def period_ns(self) -> int:
        return round(self.period_ms * 1_000_000)

    @property
    def stale_timeout_ns(self) -> int:
        return round(self.stale_timeout_ms * 1_000_000)

    @property
    def record_capacity_ticks(self) -> int:
        """Ticks the recorder is allocated for before the run: the whole run when its duration is
        known, else the first of the chunks it grows by (`GROWTH_CHUNK_TICKS`)."""
        if self.duration_s is None:
            return GROWTH_CHUNK_TICKS
        # Rounded up, plus one: releases at t0, t0 + period, ... before t0 + duration.
        return math.ceil(self.duration_s * 1000.0 / self.period_ms) + 1
