"""The loop's configuration (pydantic): what every client of the LPC runtime takes, for any
robot (`c5g-client`, `nao-client`), validated once; a robot's client adds its own fields and its
periods (`c5g_client.config.ClientConfig`, `nao_client.config.NaoClientConfig`). The flags are
generated from the fields (`teleop_cli`).

Every value has its unit in its name. The loop reads the derived integer nanoseconds
(`period_ns`, `stale_timeout_ns`) so that no float arithmetic happens in a tick; the composition
root (`lpc.assembly`) reads the period once, as `period_ns`, and builds every part from it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from lpc.realtime import DEFAULT_PRIORITY
from lpc.state_server import DEFAULT_STATE_RATE_HZ
from lpc.timer import DEFAULT_SPIN_NS
from teleop_cli.flags import Flag

__all__ = ["DEFAULT_PORT", "DEFAULT_STALE_TIMEOUT_MS", "LoopClientConfig"]

# SPEC section 6: no valid packet for this long and the target becomes a smooth stop.
DEFAULT_STALE_TIMEOUT_MS = 200.0
# The server's default port (teleop-server --port).
DEFAULT_PORT = 5000
# An observer that sent overrides and is silent this long brings the fail-safe (lpc.override).
DEFAULT_OVERRIDE_TIMEOUT_MS = 200.0


class LoopClientConfig(BaseModel):
    """What every client of the link and the loop takes: the flags and the keys of its
    `--config` file. A robot's client adds its own fields and its periods.

    To add a flag, add a field here: one line with its type, default, constraints and a
    ``description`` (the `--help` text). The flag is the field's name with dashes
    (`stale_timeout_ms` is `--stale-timeout-ms`), its TOML key the field's name, its error
    messages name the flag; a ``Flag`` in ``Annotated`` only for what cannot be derived (another
    flag name, a metavar; see `teleop_cli.flags`). Floats are finite (inf and nan are refused).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    allowed_periods_ms: ClassVar[tuple[float, ...]] = ()
    """The periods this robot's controller offers (empty: any positive period)."""
    periods_of: ClassVar[str] = ""
    """Whose periods they are, for the error message ("the C5G allows")."""

    host: str = Field(default="127.0.0.1", min_length=1, description="server address")
    port: int = Field(default=DEFAULT_PORT, ge=1, le=65535, description="server port")
    period_ms: Annotated[float, Flag(metavar="MS")] = Field(
        default=2.0, gt=0.0, description="loop period"
    )
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="run this many seconds (default: until SIGINT/SIGTERM)"
    )
    report_path: Annotated[Path | None, Flag(name="--report", metavar="FILE")] = Field(
        default=None, description="write the JSON report here (default: stdout)"
    )
    trajectory_path: Annotated[Path | None, Flag(name="--trajectory", metavar="FILE")] = Field(
        default=None, description="write the per-tick CSV here"
    )
    stale_timeout_ms: Annotated[float, Flag(metavar="MS")] = Field(
        default=DEFAULT_STALE_TIMEOUT_MS,
        gt=0.0,
        description="hold after this long without a valid packet",
    )
    fault_after_misses: Annotated[int | None, Flag(metavar="N")] = Field(
        default=None, ge=1, description="timeout fault after N missed cycles in a row (default off)"
    )
    realtime: Annotated[bool, Flag(negatable=True)] = Field(
        default=True, description="SCHED_FIFO, mlockall, affinity, cpu_dma_latency"
    )
    priority: int = Field(default=DEFAULT_PRIORITY, ge=1, le=99, description="SCHED_FIFO priority")
    cpu: Annotated[int | None, Flag(metavar="N")] = Field(
        default=None, ge=0, description="pin to this CPU"
    )
    mlock: Annotated[bool, Flag(name="--no-mlock")] = Field(
        default=True, description="do not mlockall"
    )
    dma_latency: Annotated[bool, Flag(name="--no-dma-latency")] = Field(
        default=True, description="do not hold /dev/cpu_dma_latency at 0"
    )
    gui: bool = Field(default=False, description="open the pybullet window")
    tls_ca: Annotated[Path | None, Flag(metavar="PEM")] = Field(
        default=None,
        description="run the link over TLS, trusting this CA file (default off: the real LPC "
        "speaks plain TCP)",
    )
    tls_server_name: Annotated[str | None, Flag(metavar="NAME")] = Field(
        default=None, description="name to check in the server's certificate (default: --host)"
    )
    spin_us: Annotated[float, Flag(metavar="US")] = Field(
        default=DEFAULT_SPIN_NS / 1000.0,
        ge=0.0,
        description="spin this long before each release instead of sleeping",
    )
    status: Annotated[bool | None, Flag(negatable=True)] = Field(
        default=None, description="live status line (default: on when stderr is a terminal)"
    )
    state_port: Annotated[int | None, Flag(metavar="N")] = Field(
        default=None, ge=1, le=65535, description="stream the state to observers on this port (off)"
    )
    state_host: str = Field(
        default="127.0.0.1", min_length=1, description="address the state stream listens on"
    )
    state_rate_hz: float | None = Field(
        default=None,
        gt=0.0,
        description=f"state messages per second to each observer (default: "
        f"{DEFAULT_STATE_RATE_HZ:g}, or the loop's rate when it is lower)",
    )
    override_timeout_ms: Annotated[float, Flag(metavar="MS")] = Field(
        default=DEFAULT_OVERRIDE_TIMEOUT_MS,
        gt=0.0,
        description="an observer that sent overrides and is silent this long: override 0",
    )

    @field_validator("period_ms")
    @classmethod
    def _period_is_allowed(cls, value: float) -> float:
        periods = cls.allowed_periods_ms
        if periods and not any(abs(value - allowed) < 1e-9 for allowed in periods):
            allowed = ", ".join(f"{p:g}" for p in periods)
            raise ValueError(f"period {value:g} ms is not one {cls.periods_of} ({allowed})")
        return value

    @model_validator(mode="after")
    def _spin_shorter_than_the_period(self) -> LoopClientConfig:
        if self.spin_us * 1000.0 >= self.period_ms * 1_000_000.0:
            raise ValueError(
                f"--spin-us {self.spin_us:g} must be shorter than the period "
                f"(--period-ms {self.period_ms:g})"
            )
        return self

    @model_validator(mode="after")
    def _state_rate_at_most_the_tick_rate(self) -> LoopClientConfig:
        rate = self.state_rate_hz
        if rate is not None and rate > 1000.0 / self.period_ms + 1e-9:
            raise ValueError(
                f"--state-rate-hz {rate:g} is above the loop's "
                f"{1000.0 / self.period_ms:g} Hz (--period-ms {self.period_ms:g})"
            )
        return self

    @property
    def spin_ns(self) -> int:
        return round(self.spin_us * 1000.0)

    @property
    def period_ns(self) -> int:
        """The loop's period, the one value the composition root builds every part from."""
        return round(self.period_ms * 1_000_000)

    @property
    def stale_timeout_ns(self) -> int:
        return round(self.stale_timeout_ms * 1_000_000)

    @property
    def duration_ns(self) -> int | None:
        return round(self.duration_s * 1e9) if self.duration_s is not None else None

    @property
    def state_rate_in_effect_hz(self) -> float:
        """`state_rate_hz`, or by default `DEFAULT_STATE_RATE_HZ` capped at the loop's rate."""
        if self.state_rate_hz is not None:
            return self.state_rate_hz
        return min(DEFAULT_STATE_RATE_HZ, 1000.0 / self.period_ms)
