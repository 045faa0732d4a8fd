"""The bridge's configuration: one frozen pydantic model, the ``teleop-bridge`` flags and the keys
of its ``--config`` TOML file (flags generated from the fields by `teleop_cli`)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from kits import RobotName
from ros2_wire.rmw_zenoh import NodeName
from teleop_cli.flags import Flag

__all__ = ["DEFAULT_FOXGLOVE_PORT", "BridgeConfig", "default_domain_id", "resolve_transport"]

DEFAULT_FOXGLOVE_PORT = 8765
"""Foxglove's own default WebSocket port."""
DEFAULT_NODE_NAME = "teleop_bridge"
ZENOH = "zenoh (rmw_zenoh's transport)"
RosTransport = Literal["zenoh", "rclpy", "both", "auto"]
"""zenoh in rmw_zenoh's format, a real rclpy node on the user's middleware, both at once, or
`auto` (`resolve_transport`)."""
FOXGLOVE = "Foxglove WebSocket"


def default_domain_id() -> int:
    """ROS_DOMAIN_ID when it is set to a number, else 0 (as ROS 2 does)."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    return int(text) if text.isdigit() else 0


def resolve_transport(*, zenoh_flags: bool) -> Literal["zenoh", "rclpy"]:
    """What ``--ros auto`` runs: zenoh when a zenoh flag is given or ``RMW_IMPLEMENTATION`` is
    rmw_zenoh_cpp (the user's ROS 2 speaks zenoh: the native path needs no rclpy), else rclpy
    when it imports here (the ros2 extra, a sourced ROS 2: the user's own middleware), else
    zenoh. Not the default: an import that happens to succeed does not change what a command
    line already meant."""
    if zenoh_flags or os.environ.get("RMW_IMPLEMENTATION", "").strip() == "rmw_zenoh_cpp":
        return "zenoh"
    return "rclpy" if importlib.util.find_spec("rclpy") is not None else "zenoh"


def _address(text: str) -> str:
    host, sep, port = text.rpartition(":")
    if not sep or not host.strip("[]") or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"must be HOST:PORT, got {text!r}")
    return text


class BridgeConfig(BaseModel):
    """Everything a bridge run needs."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    client: Annotated[str, Flag(metavar="HOST:PORT")] = Field(
        description="the LPC's state stream (c5g-client --state-port)"
    )
    server: Annotated[str | None, Flag(metavar="HOST:PORT")] = Field(
        default=None,
        description="also read teleop-server's packet stream: the targets as teleop/packet "
        "(the bridge is then one of the server's clients)",
    )
    frames: Annotated[Path | None, Flag(metavar="FILE")] = Field(
        default=None,
        description="teleop-server --frame-log FILE: the operator's skeleton as operator/skeleton",
    )
    arm: Literal["left", "right"] = Field(
        default="left", description="the operator's driving arm, red in the skeleton"
    )
    robot: RobotName = Field(
        default="comau", description="the robot of the state stream (joint names, URDF)"
    )
    namespace: Annotated[str, Flag(metavar="NS")] = Field(
        default="/", description="ROS namespace of the node and its topics, e.g. /robot1"
    )
    node_name: Annotated[str, Flag(metavar="NAME")] = Field(
        default=DEFAULT_NODE_NAME, description="ROS node name"
    )
    ros: RosTransport = Field(
        default="zenoh",
        description="how the topics reach ROS 2: zenoh (rmw_zenoh's wire format, no ROS "
        "installation), rclpy (a real node on RMW_IMPLEMENTATION's middleware, Fast DDS by "
        "default: the ros2 extra or a sourced ROS 2), both (the same messages on each), or "
        "auto (rclpy when it imports and RMW_IMPLEMENTATION is not rmw_zenoh_cpp, else zenoh)",
    )
    ros_domain_id: Annotated[int, Flag(metavar="N")] = Field(
        default_factory=default_domain_id,
        ge=0,
        le=232,
        validate_default=True,
        description="ROS domain (ROS_DOMAIN_ID)",
    )
    zenoh_connect: Annotated[
        tuple[str, ...], Flag(metavar="ENDPOINT", repeatable=True, group=ZENOH)
    ] = Field(
        default=(),
        description="join a zenoh router or peer, e.g. tcp/localhost:7447 (rmw_zenoh's router, "
        "the default when no --zenoh-listen is given); unreachable at start: exit 2",
    )
    zenoh_listen: Annotated[
        tuple[str, ...], Flag(metavar="ENDPOINT", repeatable=True, group=ZENOH)
    ] = Field(
        default=(),
        description="be the zenoh peer others connect to, e.g. tcp/127.0.0.1:7447",
    )
    zenoh_config: Annotated[Path | None, Flag(metavar="FILE", group=ZENOH)] = Field(
        default=None,
        description="a zenoh JSON5 configuration (TLS, access control, ...) the flags override",
    )
    foxglove: Annotated[bool, Flag(negatable=True, group=FOXGLOVE)] = Field(
        default=True, description="serve Foxglove's WebSocket protocol"
    )
    foxglove_host: Annotated[str, Flag(metavar="HOST", group=FOXGLOVE)] = Field(
        default="127.0.0.1", min_length=1, description="address Foxglove connects to"
    )
    foxglove_port: Annotated[int, Flag(metavar="N", group=FOXGLOVE)] = Field(
        default=DEFAULT_FOXGLOVE_PORT, ge=0, le=65535, description="its port, 0 = any free"
    )
    diagnostics_rate_hz: Annotated[float, Flag(name="--diagnostics-rate", metavar="HZ")] = Field(
        default=1.0, gt=0.0, le=100.0, description="diagnostics publication rate"
    )
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="stop after S seconds (never)"
    )

    @field_validator("client", "server")
    @classmethod
    def _addresses(cls, value: str | None) -> str | None:
        return None if value is None else _address(value)

    @model_validator(mode="after")
    def _consistent(self) -> BridgeConfig:
        NodeName(domain_id=self.ros_domain_id, namespace=self.namespace, name=self.node_name)
        if self.zenoh_flags_given and not self.uses_zenoh:
            raise ValueError(
                "--zenoh-connect, --zenoh-listen, --zenoh-config need --ros zenoh or --ros both"
            )
        return self

    @property
    def zenoh_flags_given(self) -> bool:
        return bool(self.zenoh_connect or self.zenoh_listen or self.zenoh_config is not None)

    @property
    def transport(self) -> Literal["zenoh", "rclpy", "both"]:
        """`ros` with `auto` resolved (`resolve_transport`)."""
        if self.ros != "auto":
            return self.ros
        return resolve_transport(zenoh_flags=self.zenoh_flags_given)

    @property
    def uses_zenoh(self) -> bool:
        return self.transport in ("zenoh", "both")

    @property
    def uses_rclpy(self) -> bool:
        return self.transport in ("rclpy", "both")

    @property
    def node(self) -> NodeName:
        return NodeName(domain_id=self.ros_domain_id, namespace=self.namespace, name=self.node_name)
