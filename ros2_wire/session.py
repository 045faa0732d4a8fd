"""A zenoh session that takes part in the ROS 2 graph as one rmw_zenoh node.

`ZenohSettings` is where the session goes: join a router (``--zenoh-connect``, rmw_zenoh's own
default ``tcp/localhost:7447``), be the peer others connect to (``--zenoh-listen``), or a zenoh
configuration file of the user's (``--zenoh-config``: TLS, access control, anything zenoh reads)
that the flags then override. The defaults follow rmw_zenoh_cpp 0.10.5's
``config/DEFAULT_RMW_ZENOH_SESSION_CONFIG.json5``: peer mode, multicast scouting off, listening
on loopback only (``tcp/localhost:0``): another address must be asked for.

`RosNode` declares the node's liveliness token; `publisher()` and `subscription()` declare an
endpoint with its token, as rmw_zenoh does (``rmw_publisher_data.cpp``,
``rmw_subscription_data.cpp``): every publisher an advanced publisher; a transient-local one keeps
a cache of ``depth`` samples for late subscribers, announces itself (publisher detection) and
sends a sporadic heartbeat every 500 ms so they can recover a missed last sample.
"""

from __future__ import annotations

import itertools
import json
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ros2_wire.errors import ZenohSessionError
from ros2_wire.rmw_zenoh import (
    Attachment,
    Durability,
    EntityKind,
    NodeName,
    QosProfile,
    Reliability,
    decode_attachment,
    encode_attachment,
    entity_gid,
    liveliness_key,
    topic_key,
)
from ros2_wire.types import MessageType

__all__ = ["RosNode", "RosPublisher", "RosSubscription", "ZenohSettings", "open_node"]

logger = logging.getLogger(__name__)

ROUTER_ENDPOINT = "tcp/localhost:7447"
"""Where rmw_zenoh nodes look for their router by default (rmw_zenohd listens there)."""
LOOPBACK_LISTEN = "tcp/localhost:0"
CONNECT_TIMEOUT_MS = 3000
"""How long an explicit --zenoh-connect endpoint may take to answer before the start fails."""
HEARTBEAT_PERIOD_S = 0.5
"""rmw_zenoh's SAMPLE_MISS_DETECTION_HEARTBEAT_PERIOD (500 ms) for transient-local publishers."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ZenohSettings:
    """Where the session goes. With neither `connect` nor `listen`: rmw_zenoh's router."""

    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()
    config_file: Path | None = None

    def zenoh_config(self) -> Any:
        """The `zenoh.Config` of these settings; ZenohSessionError for a bad file or endpoint."""
        import zenoh

        try:
            if self.config_file is not None:
                config = zenoh.Config.from_file(str(self.config_file))
            else:
                config = zenoh.Config()
                config.insert_json5("mode", json.dumps("peer"))
                config.insert_json5("scouting/multicast/enabled", "false")
                config.insert_json5("listen/endpoints", json.dumps([LOOPBACK_LISTEN]))
                if not self.listen:
                    config.insert_json5("connect/endpoints", json.dumps([ROUTER_ENDPOINT]))
            if self.connect:
                config.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
            if self.connect or (self.config_file is None and not self.listen):
                # An endpoint asked for must answer at start: fail, do not wait forever.
                config.insert_json5("connect/timeout_ms", str(CONNECT_TIMEOUT_MS))
                config.insert_json5("connect/exit_on_failure", "true")
            if self.listen:
                config.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
                if self.config_file is None and not self.connect:
                    config.insert_json5("connect/endpoints", "[]")
                config.insert_json5("listen/exit_on_failure", "true")
        except (zenoh.ZError, ValueError) as exc:
            where = f"{self.config_file}: " if self.config_file is not None else ""
            raise ZenohSessionError(f"{where}bad zenoh configuration: {exc}") from exc
        return config

    def describe(self) -> str:
        parts = []
        if self.config_file is not None:
            parts.append(f"config {self.config_file}")
        if self.connect or (self.config_file is None and not self.listen):
            parts.append("connect " + ", ".join(self.connect or (ROUTER_ENDPOINT,)))
        if self.listen:
            parts.append("listen " + ", ".join(self.listen))
        return "; ".join(parts)


class RosPublisher:
    """One ROS 2 publisher: `publish(cdr)` puts the CDR bytes with rmw_zenoh's attachment."""

    __slots__ = ("_lock", "_publisher", "_sequence", "gid", "key", "mtype", "token", "topic")

    def __init__(self, publisher: Any, *, key: str, token: str, topic: str, mtype: MessageType):
        self._publisher = publisher
        self._lock = threading.Lock()
        self._sequence = 0
        self.key = key
        self.token = token
        self.topic = topic
        self.mtype = mtype
        self.gid = entity_gid(token)

    def publish(self, cdr: bytes) -> int:
        """Put one message; returns its sequence number (1 for the first)."""
        with self._lock:
            self._sequence += 1
            sequence = self._sequence
            attachment = encode_attachment(sequence, time.time_ns(), self.gid)
            self._publisher.put(cdr, attachment=attachment)
        return sequence


class RosSubscription:
    """One ROS 2 subscription of exactly one key: `on_message(cdr, attachment)` per sample with
    a valid rmw_zenoh attachment; a sample without one is counted in `rejected` and dropped, as
    rmw_zenoh drops it."""

    def __init__(
        self,
        session: Any,
        *,
        key: str,
        token: str,
        topic: str,
        mtype: MessageType,
        on_message: Callable[[bytes, Attachment], None],
    ) -> None:
        self.key = key
        self.token = token
        self.topic = topic
        self.mtype = mtype
        self.gid = entity_gid(token)
        self.rejected = 0
        """Samples not taken (another key, no attachment, a bad attachment): counted, the first
        one logged with its reason."""
        self._on_message = on_message
        self._subscriber = session.declare_subscriber(key, self._sample)

    def _sample(self, sample: Any) -> None:
        if str(sample.key_expr) != self.key:  # exactly this topic, type and hash
            self._reject(f"a sample on {sample.key_expr}, not {self.key}")
            return
        raw = sample.attachment
        if raw is None:
            self._reject("a sample without rmw_zenoh's attachment")
            return
        try:
            attachment = decode_attachment(raw.to_bytes())
        except ValueError as exc:
            self._reject(str(exc))
            return
        self._on_message(sample.payload.to_bytes(), attachment)

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        if self.rejected == 1:
            logger.warning(
                "%s: %s: not taken (further ones counted, not logged)", self.topic, reason
            )

    def undeclare(self) -> None:
        self._subscriber.undeclare()


@dataclass
class RosNode:
    """A ROS 2 node on an open zenoh session; `close()` undeclares everything and closes it."""

    session: Any
    name: NodeName
    zid: str
    _ids: itertools.count[int] = field(default_factory=itertools.count)
    _tokens: list[Any] = field(default_factory=list)
    _undeclare: list[Any] = field(default_factory=list)
    node_id: int = -1
    node_token: str = ""

    def __post_init__(self) -> None:
        self.node_id = next(self._ids)
        self.node_token = liveliness_key(
            node=self.name,
            zid=self.zid,
            node_id=self.node_id,
            entity_id=self.node_id,
            kind=EntityKind.NODE,
        )
        self._tokens.append(self.session.liveliness().declare_token(self.node_token))

    def _endpoint_token(
        self, kind: EntityKind, topic: str, mtype: MessageType, qos: QosProfile
    ) -> str:
        return liveliness_key(
            node=self.name,
            zid=self.zid,
            node_id=self.node_id,
            entity_id=next(self._ids),
            kind=kind,
            topic=topic,
            mtype=mtype,
            qos=qos,
        )

    def publisher(self, topic: str, mtype: MessageType, qos: QosProfile) -> RosPublisher:
        """Declare a publisher of `topic` (resolved in the node's namespace)."""
        import zenoh
        import zenoh.ext

        topic = self.name.resolve(topic)
        key = topic_key(self.name.domain_id, topic, mtype)
        token = self._endpoint_token(EntityKind.PUBLISHER, topic, mtype, qos)
        options: dict[str, Any] = {"congestion_control": zenoh.CongestionControl.DROP}
        if qos.durability == Durability.TRANSIENT_LOCAL:
            options["cache"] = zenoh.ext.CacheConfig(qos.depth)
            options["publisher_detection"] = True
            if qos.reliability == Reliability.RELIABLE:
                options["sample_miss_detection"] = zenoh.ext.MissDetectionConfig(
                    heartbeat=None, sporadic_heartbeat=HEARTBEAT_PERIOD_S
                )
        publisher = zenoh.ext.declare_advanced_publisher(self.session, key, **options)
        self._undeclare.append(publisher)
        self._tokens.append(self.session.liveliness().declare_token(token))
        return RosPublisher(publisher, key=key, token=token, topic=topic, mtype=mtype)

    def subscription(
        self,
        topic: str,
        mtype: MessageType,
        qos: QosProfile,
        on_message: Callable[[bytes, Attachment], None],
    ) -> RosSubscription:
        """Declare a subscription of `topic` (resolved in the node's namespace)."""
        topic = self.name.resolve(topic)
        key = topic_key(self.name.domain_id, topic, mtype)
        token = self._endpoint_token(EntityKind.SUBSCRIPTION, topic, mtype, qos)
        subscription = RosSubscription(
            self.session, key=key, token=token, topic=topic, mtype=mtype, on_message=on_message
        )
        self._undeclare.append(subscription)
        self._tokens.append(self.session.liveliness().declare_token(token))
        return subscription

    def close(self) -> None:
        for token in reversed(self._tokens):
            token.undeclare()
        for entity in reversed(self._undeclare):
            entity.undeclare()
        self._tokens.clear()
        self._undeclare.clear()
        self.session.close()


def open_node(settings: ZenohSettings, name: NodeName) -> RosNode:
    """Open the session and declare the node; ZenohSessionError with the reason when the session
    cannot open (a connect endpoint that does not answer, a listen address in use, a bad file)."""
    import zenoh

    config = settings.zenoh_config()
    try:
        session = zenoh.open(config)
    except zenoh.ZError as exc:
        raise ZenohSessionError(
            f"cannot open the zenoh session ({settings.describe()}): {exc}"
        ) from exc
    return RosNode(session=session, name=name, zid=str(session.info.zid()))
