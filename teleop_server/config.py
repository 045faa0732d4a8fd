"""The server's configuration: one frozen pydantic model of the `teleop-server` options.

Field names are the CLI flags with dashes turned into underscores (`--filter-window` is
`filter_window`, `--rate` is `rate_hz`, `--duration` is `duration_s`); `FLAG_BY_FIELD` maps back,
so a validation error names the flag the user typed.
"""

from __future__ import annotations

import ipaddress
import math
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from teleop_server.filter import FilterName, FilterSettings
from teleop_server.nao.gestures import (
    DEFAULT_CROUCH_THRESHOLD_M,
    DEFAULT_STEP_THRESHOLD_M,
    DEFAULT_TURN_THRESHOLD_DEG,
)
from teleop_server.nao.walk import (
    DEFAULT_SIDE_SPEED_M_S,
    DEFAULT_TURN_SPEED_RAD_S,
    DEFAULT_WALK_SPEED_M_S,
)
from teleop_server.one_euro import (
    DEFAULT_BETA,
    DEFAULT_D_CUTOFF_HZ,
    DEFAULT_MIN_CUTOFF_HZ,
    OneEuroParameters,
)

DEFAULT_HOST = "127.0.0.1"
"""Loopback by default: the link is plain TCP, exposing it is the user's explicit choice."""
DEFAULT_PORT = 5000
DEFAULT_RATE_HZ = 30.0
"""The Kinect/NiTE skeleton rate of the thesis."""
DEFAULT_FILTER_WINDOW = 20
"""Moving-average length of thesis eq. 4.13."""
DEFAULT_CLIENT_QUEUE_PACKETS = 256
"""Per-client backlog: ~8.5 s at 30 Hz, 0.25 s at 1 kHz; older unsent targets are dropped."""
DEFAULT_SNDBUF_BYTES = 8192
"""Kernel send buffer per client (Linux doubles it: ~290 packets). Small on purpose: a slow client
should get the newest targets, not minutes of stale ones queued in the kernel. 0 = OS default."""
MAX_RATE_HZ = 100_000.0
"""Far above any tracker; guards against a typo that would spin the loop."""

IpNetwork = ipaddress.IPv4Network | ipaddress.IPv6Network

FLAG_BY_FIELD: dict[str, str] = {
    "rate_hz": "--rate",
    "duration_s": "--duration",
    "sndbuf_bytes": "--sndbuf-bytes",
    "hand_length_m": "--hand-length",
    "one_euro_min_cutoff_hz": "--one-euro-min-cutoff",
    "one_euro_d_cutoff_hz": "--one-euro-d-cutoff",
    "step_threshold_m": "--step-threshold",
    "turn_threshold_deg": "--turn-threshold",
    "crouch_threshold_m": "--crouch-threshold",
    "walk_speed_m_s": "--walk-speed",
    "side_speed_m_s": "--side-speed",
    "turn_speed_rad_s": "--turn-speed",
}


def flag_of(field: str) -> str:
    """The CLI flag that sets `field`."""
    return FLAG_BY_FIELD.get(field, "--" + field.replace("_", "-"))


class ServerConfig(BaseModel):
    """Everything a server run needs; validated on construction."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str = Field(default="synthetic", min_length=1)
    """`synthetic`, a `.jsonl` recording or a `.bvh` motion capture file."""
    robot: Literal["comau", "nao"] = "comau"
    """The robot the stream is for: the Comau's `j`/`i` packets, or NAO's `a`/`w` packets."""
    commands: str | None = None
    """NAO: a file of timed recognised utterances, or `-` for standard input."""
    step_threshold_m: float = Field(
        default=DEFAULT_STEP_THRESHOLD_M, gt=0.0, le=2.0, allow_inf_nan=False
    )
    """NAO: the operator's step that walks the robot (m)."""
    turn_threshold_deg: float = Field(
        default=DEFAULT_TURN_THRESHOLD_DEG, gt=0.0, lt=90.0, allow_inf_nan=False
    )
    """NAO: the turn of the operator's shoulder line that turns the robot (degrees)."""
    crouch_threshold_m: float = Field(
        default=DEFAULT_CROUCH_THRESHOLD_M, gt=0.0, le=1.5, allow_inf_nan=False
    )
    """NAO: how far the operator's neck drops for a crouch (m)."""
    walk_speed_m_s: float = Field(
        default=DEFAULT_WALK_SPEED_M_S, gt=0.0, le=0.5, allow_inf_nan=False
    )
    """NAO: the constant forward and backward walking speed."""
    side_speed_m_s: float = Field(
        default=DEFAULT_SIDE_SPEED_M_S, gt=0.0, le=0.5, allow_inf_nan=False
    )
    """NAO: the constant sideways walking speed."""
    turn_speed_rad_s: float = Field(
        default=DEFAULT_TURN_SPEED_RAD_S, gt=0.0, le=2.0, allow_inf_nan=False
    )
    """NAO: the constant turning speed."""
    mode: Literal["joints", "ik"] = "joints"
    arm: Literal["left", "right"] = "left"
    filter: FilterName = "moving-average"
    """The filter after retargeting: eq. 4.13's moving average, the One Euro filter or none."""
    filter_window: int = Field(default=DEFAULT_FILTER_WINDOW, ge=1, le=10_000)
    one_euro_min_cutoff_hz: float = Field(
        default=DEFAULT_MIN_CUTOFF_HZ, gt=0.0, le=1e6, allow_inf_nan=False
    )
    one_euro_beta: float = Field(default=DEFAULT_BETA, ge=0.0, le=1e6, allow_inf_nan=False)
    one_euro_d_cutoff_hz: float = Field(
        default=DEFAULT_D_CUTOFF_HZ, gt=0.0, le=1e6, allow_inf_nan=False
    )
    host: str = Field(default=DEFAULT_HOST, min_length=1)
    port: int = Field(default=DEFAULT_PORT, ge=0, le=65535)
    """0 lets the OS pick a free port (the startup line says which)."""
    pace: Literal["realtime", "none"] = "realtime"
    rate_hz: float = Field(default=DEFAULT_RATE_HZ, gt=0.0, le=MAX_RATE_HZ, allow_inf_nan=False)
    duration_s: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)
    seed: int = Field(default=0, ge=0)
    noise_mm: float = Field(default=0.0, ge=0.0, le=1000.0, allow_inf_nan=False)
    """Synthetic operator: Gaussian noise on every point (standard deviation, mm)."""
    bvh_mapping: str | None = None
    loop_source: bool = False
    wait_clients: int = Field(default=0, ge=0, le=10_000)
    once: bool = False
    send_log: Path | None = None
    max_clients: int | None = Field(default=None, ge=1, le=100_000)
    allow: tuple[IpNetwork, ...] = ()
    """Peers admitted; empty admits every peer (the loopback default host already limits them)."""
    tls_cert: Path | None = None
    """PEM certificate chain: serve the link over TLS (off by default: the real LPC speaks plain
    TCP; for links that cross an untrusted network)."""
    tls_key: Path | None = None
    """PEM private key, when it is not in the certificate file."""
    client_queue: int = Field(default=DEFAULT_CLIENT_QUEUE_PACKETS, ge=1, le=1_000_000)
    sndbuf_bytes: int = Field(default=DEFAULT_SNDBUF_BYTES, ge=0, le=64 << 20)
    rt_priority: int = Field(default=0, ge=0, le=99)
    """SCHED_FIFO priority for the server process (0 = normal scheduling)."""
    ik_scale: float = Field(default=1000.0, gt=0.0, allow_inf_nan=False)
    """IK target: millimetres of robot per metre of operator (SPEC 4, eq. 4.14)."""
    ik_offset_mm: tuple[float, float, float] = (2000.0, 0.0, 1200.0)
    """IK target: offsets added to x, y, z (mm; SPEC 4, eq. 4.14)."""
    ik_orientation_deg: tuple[float, float, float] = (0.0, 135.0, 0.0)
    """IK target: the fixed flange orientation, ZYZ phi, theta, psi (degrees)."""
    hand_length_m: float = Field(default=0.18, gt=0.0, allow_inf_nan=False)
    """Hand length for the wrist and fingertip of a hand point cloud (SPEC 4)."""
    loop: Literal["auto", "uvloop", "asyncio"] = "auto"
    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = "INFO"

    @model_validator(mode="after")
    def _consistent(self) -> ServerConfig:
        if self.once and self.loop_source:
            raise ValueError("--once and --loop-source exclude each other")
        if self.max_clients is not None and self.wait_clients > self.max_clients:
            raise ValueError(
                f"--wait-clients {self.wait_clients} can never be met with "
                f"--max-clients {self.max_clients}"
            )
        for name in ("ik_offset_mm", "ik_orientation_deg"):
            if not all(math.isfinite(v) for v in getattr(self, name)):
                raise ValueError(f"{flag_of(name)} must be finite numbers")
        if self.noise_mm > 0.0 and self.source != "synthetic":
            raise ValueError("--noise-mm applies to --source synthetic only")
        if self.commands is not None and self.robot != "nao":
            raise ValueError("--commands applies to --robot nao only")
        if self.tls_key is not None and self.tls_cert is None:
            raise ValueError("--tls-key needs --tls-cert")
        return self

    @property
    def filter_settings(self) -> FilterSettings:
        """The filter these options choose."""
        return FilterSettings(
            kind=self.filter,
            window=self.filter_window,
            one_euro=OneEuroParameters(
                min_cutoff_hz=self.one_euro_min_cutoff_hz,
                beta=self.one_euro_beta,
                d_cutoff_hz=self.one_euro_d_cutoff_hz,
            ),
        )

    def admits(self, address: str) -> bool:
        """True when a peer at `address` may connect (`--allow`); unparsable addresses may not."""
        if not self.allow:
            return True
        try:
            peer = ipaddress.ip_address(address.split("%", 1)[0])
        except ValueError:
            return False
        if isinstance(peer, ipaddress.IPv6Address) and peer.ipv4_mapped is not None:
            peer = peer.ipv4_mapped
        return any(peer in network for network in self.allow)
