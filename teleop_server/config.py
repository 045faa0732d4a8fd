"""The server's configuration: one frozen pydantic model of the `teleop-server` options, the
flags and the keys of its `--config` TOML file (the flags are generated from the fields by
`teleop_cli`).

Field names are the CLI flags with dashes turned into underscores (`--max-clients` is
`max_clients`; `--rate` is `rate_hz`, `--duration` is `duration_s`, `--hand-length` is
`hand_length_m`), so a validation error names the flag the user typed. The filter, the wrist,
the NAO's gestures and its walk are models of their own, nested here (`FilterSettings`,
`WristSettings`, `GestureConfig`, `WalkSpeeds`): their fields are flags like the others
(`--filter-window`, `--wrist-singular-deg`, `--walk-speed`) and a table of the file (`[filter]`,
`[wrist]`, `[gestures]`, `[walk]`); see docs/configuration.md.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

from kits import DEFAULT_ROBOT, RobotName
from teleop_cli.flags import Flag, Nested
from teleop_server.comau.singular_bands import DEFAULT_SHOULDER_BAND_DEG, MAX_SHOULDER_BAND_DEG
from teleop_server.comau.wrist import WristSettings
from teleop_server.errors import MediaError, Ros2Error, SourceError
from teleop_server.filters.value_filter import FilterSettings
from teleop_server.nao.gestures import GestureConfig
from teleop_server.nao.walk import WalkSpeeds
from teleop_server.robot_kit import all_kits, flag_group, retargeting_kit
from teleop_server.serving.settings import IpNetwork
from teleop_server.sources.spec import SYNTHETIC, SourceSpec, parse_source
from teleop_server.sources.vision.settings import CameraSettings

DEFAULT_HOST = "127.0.0.1"
"""Loopback by default: the link is plain TCP, exposing it is the user's explicit choice."""
DEFAULT_PORT = 5000
DEFAULT_RATE_HZ = 30.0
"""The Kinect/NiTE skeleton rate of the thesis."""
DEFAULT_FILTER = FilterSettings(kind="one-euro")
"""The server's filter: One Euro, low lag (the interpolator study in docs); eq. 4.13's moving
average stays one flag away."""
DEFAULT_CLIENT_QUEUE_PACKETS = 256
"""Per-client backlog: ~8.5 s at 30 Hz, 0.25 s at 1 kHz; older unsent targets are dropped."""
DEFAULT_SNDBUF_BYTES = 8192
"""Kernel send buffer per client (Linux doubles it: ~290 packets). Small on purpose: a slow client
should get the newest targets, not minutes of stale ones queued in the kernel. 0 = OS default."""
MAX_RATE_HZ = 100_000.0
"""Far above any tracker; guards against a typo that would spin the loop."""

NAO = flag_group("nao")
"""The help section of the NAO stream's flags."""
CAMERA = "camera and video sources"
"""The help section of the flags of `--source camera`, a video file or a folder of images."""
ROS2 = "ROS 2 (--source ros2:TOPIC, over zenoh or through rclpy)"
"""The help section of the ROS 2 source's flags."""


def _ros_domain_id() -> int:
    """ROS_DOMAIN_ID when it is a number, else 0, as ROS 2 reads it."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    return int(text) if text.isdigit() else 0


class Ros2Settings(BaseModel):
    """Where `--source ros2:TOPIC` meets ROS 2: the zenoh session and the domain (flags of
    `teleop-server`, its `[ros2]` table; `teleop_server.sources.ros2.source`)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    zenoh_connect: Annotated[tuple[str, ...], Flag(metavar="ENDPOINT", repeatable=True)] = Field(
        default=(),
        description="join a zenoh router or peer (default: rmw_zenoh's router "
        "tcp/localhost:7447 unless --zenoh-listen); unreachable at start: an error",
    )
    zenoh_listen: Annotated[tuple[str, ...], Flag(metavar="ENDPOINT", repeatable=True)] = Field(
        default=(), description="be the zenoh peer ROS 2 nodes connect to"
    )
    zenoh_config: Annotated[Path | None, Flag(metavar="FILE")] = Field(
        default=None, description="a zenoh JSON5 configuration (TLS, access control, ...)"
    )
    ros_domain_id: Annotated[int, Flag(metavar="N")] = Field(
        default_factory=_ros_domain_id,
        ge=0,
        le=232,
        description="ROS domain of the command topic (ROS_DOMAIN_ID, else 0)",
    )
    ros: Literal["zenoh", "rclpy"] = Field(
        default="zenoh",
        description="how the command topic is read: zenoh (rmw_zenoh's wire format, no ROS "
        "installation) or rclpy (a real node on RMW_IMPLEMENTATION's middleware, Fast DDS by "
        "default: the ros2 extra or a sourced ROS 2)",
    )
    ros_discovery_range: Literal["localhost", "subnet", "off", "system_default"] = Field(
        default="localhost",
        description="with --ros rclpy: whose nodes the server's node discovers "
        "(ROS_AUTOMATIC_DISCOVERY_RANGE): localhost, only this machine's (the default: who may "
        "move the robot); subnet; off; system_default, as the environment says",
    )

    @property
    def zenoh_flags_given(self) -> bool:
        return bool(self.zenoh_connect or self.zenoh_listen or self.zenoh_config is not None)


class ServerConfig(BaseModel):
    """Everything a server run needs: the `teleop-server` flags and its `--config` file.

    To add a flag, add a field here: one line with its type, default, constraints and a
    ``description`` (the `--help` text). The flag is the field's name with dashes
    (`max_clients` is `--max-clients`), its TOML key the field's name, its error messages name
    the flag; a ``Flag`` in ``Annotated`` only for what cannot be derived (another flag name, a
    metavar, a help section; see `teleop_cli.flags`). Floats are finite (inf and nan refused).
    A group of flags that is a concept of its own (a filter, a camera) is a model of its own,
    nested as one field (``Nested`` in ``Annotated``: the flags' prefix and help section); its
    fields are flags as above and its TOML table is the field's name.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    source: str = Field(
        default=SYNTHETIC,
        min_length=1,
        description="synthetic, FILE.jsonl, FILE.bvh, camera, camera:N, a video "
        "(FILE.mp4 .avi .mkv .mov .webm), a folder of images, or ros2:TOPIC (ROS 2 joint "
        "commands, std_msgs/Float64MultiArray, e.g. ros2:/position_controller/commands; or a "
        "skeleton, visualization_msgs/MarkerArray, ros2:/operator/skeleton)",
    )
    robot: RobotName = Field(
        default=DEFAULT_ROBOT,
        description="; ".join(f"{kit.name}: {kit.packets}" for kit in all_kits()),
    )
    mode: Literal["joints", "ik"] = Field(default="joints", description="packet mode")
    arm: Literal["left", "right"] = Field(default="left", description="driving arm")
    mirror: bool = Field(
        default=False,
        description="the robot as the operator's mirror image, as when it faces the operator "
        "(default: the same heading: the operator's left is the robot's left)",
    )
    shoulder_singular_deg: Annotated[float, Flag(metavar="DEG")] = Field(
        default=DEFAULT_SHOULDER_BAND_DEG,
        ge=0.0,
        le=MAX_SHOULDER_BAND_DEG,
        description="comau joints mode: within DEG of the vertical the reach has no azimuth "
        "and joint 1 holds",
    )
    filter: Annotated[FilterSettings, Nested(shorthand="kind")] = Field(default=DEFAULT_FILTER)
    wrist: Annotated[WristSettings, Nested(shorthand="kind")] = Field(default_factory=WristSettings)
    host: str = Field(default=DEFAULT_HOST, min_length=1, description="address to listen on")
    port: int = Field(default=DEFAULT_PORT, ge=0, le=65535, description="TCP port, 0 = any free")
    pace: Literal["realtime", "none"] = Field(
        default="realtime",
        description="realtime: each frame at its recorded time; none: as fast as possible",
    )
    rate_hz: Annotated[float, Flag(name="--rate", metavar="HZ")] = Field(
        default=DEFAULT_RATE_HZ, gt=0.0, le=MAX_RATE_HZ, description="synthetic operator frame rate"
    )
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="end the source after S seconds of its time (forever)"
    )
    seed: int = Field(default=0, ge=0, description="synthetic operator seed")
    noise_mm: Annotated[float, Flag(metavar="SIGMA")] = Field(
        default=0.0,
        ge=0.0,
        le=1000.0,
        description="synthetic operator: seeded Gaussian noise on every point, mm",
    )
    bvh_mapping: Annotated[str | None, Flag(metavar="NAME")] = Field(
        default=None, description="BVH joint-name mapping (default: detected)"
    )
    loop_source: bool = Field(default=False, description="replay a finite source forever")
    wait_clients: Annotated[int, Flag(metavar="N")] = Field(
        default=0, ge=0, le=10_000, description="start the source once N clients are connected"
    )
    once: bool = Field(
        default=False, description="exit 0 once the source is exhausted and every packet is written"
    )
    send_log: Annotated[Path | None, Flag(metavar="FILE")] = Field(
        default=None, description="write 'seq frame_ns sent_ns' per packet"
    )
    frame_log: Annotated[Path | None, Flag(metavar="FILE")] = Field(
        default=None,
        description="write each packet's skeleton frame (JSON Lines, to replay the run)",
    )
    max_clients: Annotated[int | None, Flag(metavar="N")] = Field(
        default=None, ge=1, le=100_000, description="refuse connections beyond N (no limit)"
    )
    allow: Annotated[tuple[IpNetwork, ...], Flag(metavar="CIDR", repeatable=True)] = Field(
        default=(), description="admit only peers in CIDR (repeatable; default: every peer)"
    )
    ik_scale: Annotated[float, Flag(metavar="MM_PER_M")] = Field(
        default=1000.0, gt=0.0, description="ik mode: mm of robot per m of operator, eq. 4.14"
    )
    ik_offset_mm: Annotated[tuple[float, float, float], Flag(metavar=("X", "Y", "Z"))] = Field(
        default=(2000.0, 0.0, 1200.0), description="ik mode: offsets in mm added to x, y, z"
    )
    ik_orientation_deg: Annotated[
        tuple[float, float, float], Flag(metavar=("PHI", "THETA", "PSI"))
    ] = Field(default=(0.0, 135.0, 0.0), description="ik mode: fixed flange orientation, ZYZ deg")
    hand_length_m: Annotated[float, Flag(name="--hand-length", metavar="M")] = Field(
        default=0.18, gt=0.0, description="hand length for a hand point cloud, SPEC 4"
    )
    tls_cert: Annotated[Path | None, Flag(metavar="PEM")] = Field(
        default=None, description="serve over TLS with this certificate chain (off)"
    )
    tls_key: Annotated[Path | None, Flag(metavar="PEM")] = Field(
        default=None, description="the TLS private key, if not in --tls-cert"
    )
    log_level: Annotated[Literal["DEBUG", "INFO", "WARNING", "ERROR"], Flag(parse=str.upper)] = (
        Field(default="INFO", description="stderr log level")
    )
    loop: Annotated[Literal["auto", "uvloop", "asyncio"], Flag(group="advanced")] = Field(
        default="auto",
        description="event loop: uvloop where installed (auto), or force one, for comparisons",
    )
    rt_priority: Annotated[int, Flag(metavar="N", group="advanced")] = Field(
        default=0,
        ge=0,
        le=99,
        description="run under SCHED_FIFO at priority N, best effort (0 = normal scheduling); "
        "with --pace none the server then keeps a CPU to itself",
    )
    client_queue: Annotated[int, Flag(metavar="PACKETS", group="advanced")] = Field(
        default=DEFAULT_CLIENT_QUEUE_PACKETS,
        ge=1,
        le=1_000_000,
        description="per-client backlog before the oldest packets drop",
    )
    sndbuf_bytes: Annotated[int, Flag(metavar="BYTES", group="advanced")] = Field(
        default=DEFAULT_SNDBUF_BYTES,
        ge=0,
        le=64 << 20,
        description="kernel send buffer per client, 0 = OS default",
    )

    camera: Annotated[CameraSettings, Nested(prefix="", group=CAMERA)] = Field(
        default_factory=CameraSettings
    )

    commands: Annotated[str | None, Flag(metavar="FILE", group=NAO)] = Field(
        default=None,
        description="timed recognised utterances 'T TEXT [@ CONFIDENCE]', - for stdin",
    )
    gestures: Annotated[GestureConfig, Nested(prefix="", group=NAO)] = Field(
        default_factory=GestureConfig
    )
    walk: Annotated[WalkSpeeds, Nested(prefix="", group=NAO)] = Field(default_factory=WalkSpeeds)

    ros2: Annotated[Ros2Settings, Nested(prefix="", group=ROS2)] = Field(
        default_factory=Ros2Settings
    )

    _source_spec: tuple[str, SourceSpec] | None = PrivateAttr(default=None)

    @property
    def source_spec(self) -> SourceSpec:
        """`source` parsed (once, when the configuration was validated; again only after a
        `model_copy` that changed it); the parser's `SourceError` when it names no source (the
        error is raised where the source opens, so that a bad spec fails as the source would)."""
        parsed = self._source_spec
        if parsed is None or parsed[0] != self.source:
            return parse_source(self.source)
        return parsed[1]

    @model_validator(mode="after")
    def _consistent(self) -> ServerConfig:
        spec: SourceSpec | None = None
        try:
            spec = parse_source(self.source)
        except SourceError as exc:  # opening the source says what is wrong; its kind is known
            ros2, media = isinstance(exc, Ros2Error), isinstance(exc, MediaError)
        else:
            ros2, media = spec.kind == "ros2", spec.is_media
        self._source_spec = None if spec is None else (self.source, spec)
        if self.ros2.zenoh_flags_given and not ros2:
            raise ValueError("--zenoh-connect, --zenoh-listen, --zenoh-config need --source ros2:")
        if self.ros2.zenoh_flags_given and self.ros2.ros == "rclpy":
            raise ValueError("--zenoh-connect, --zenoh-listen, --zenoh-config need --ros zenoh")
        if spec is not None and spec.command_kind not in (None, "skeleton"):
            if self.mode not in retargeting_kit(self.robot).joint_command_modes:
                raise ValueError(f"--source ros2: joint commands are j packets: {_joint_robots()}")
            if self.loop_source or self.once:
                raise ValueError("--source ros2: is live: no --loop-source, no --once")
        if self.once and self.loop_source:
            raise ValueError("--once and --loop-source exclude each other")
        if self.max_clients is not None and self.wait_clients > self.max_clients:
            raise ValueError(
                f"--wait-clients {self.wait_clients} can never be met with "
                f"--max-clients {self.max_clients}"
            )
        if self.noise_mm > 0.0 and (spec is None or spec.kind != "synthetic"):
            raise ValueError("--noise-mm applies to --source synthetic only")
        for kit in all_kits():
            for field in kit.own_flags if kit.name != self.robot else ():
                if getattr(self, field) != _default(field):
                    raise ValueError(
                        f"--{field.replace('_', '-')} applies to {kit.flag_group} only"
                    )
        if self.camera.preview is not None and not media:
            raise ValueError("--preview applies to a camera, video or image folder source only")
        if self.tls_key is not None and self.tls_cert is None:
            raise ValueError("--tls-key needs --tls-cert")
        return self


def _default(field: str) -> object:
    """The default of a `ServerConfig` field."""
    return ServerConfig.model_fields[field].get_default(call_default_factory=True)


def _joint_robots() -> str:
    """The robots and modes a ROS 2 joint command drives, as flags."""
    return " or ".join(
        f"{kit.flag_group} --mode {mode}"
        for kit in all_kits()
        for mode in sorted(kit.joint_command_modes)
    )
