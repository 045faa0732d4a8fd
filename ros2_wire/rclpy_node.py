"""A real ROS 2 node through rclpy, on whatever middleware the user's ROS 2 runs.

The other transport beside `ros2_wire.session` (zenoh in rmw_zenoh's format): the same topics,
types and QoS, but through rclpy, so on the default middleware (Fast DDS, ``rmw_fastrtps_cpp``)
or whichever ``RMW_IMPLEMENTATION`` names. rclpy comes from the ``ros2`` extra (ROS 2 Kilted's
PyPI wheels) or from a sourced ROS 2 installation; nothing else of the project is needed.

The payloads are the CDR bytes `ros2_wire.types` encodes (the same bytes as on zenoh and in
Foxglove): a publisher publishes them as a serialized message, a subscription takes them raw, so
rclpy's own message classes only name the type. A type whose Python package does not import
(``tf2_msgs``, which has no wheel) is `MessageUnavailable`: the caller leaves that topic out.

Loading checks what would otherwise end the process without a word a Python caller can catch:
rcl exits the process when ``RMW_IMPLEMENTATION`` names a middleware it cannot find, so the name
is checked against the ament index first (`check_middleware`).

Who may reach the node: ``discovery_range`` sets ``ROS_AUTOMATIC_DISCOVERY_RANGE`` for this
node's context (``localhost``: only this machine's nodes are discovered); the domain is given
explicitly; ``ROS_SECURITY_*`` (SROS2) and ``ROS_STATIC_PEERS`` are left as the environment has
them, so rcl applies them.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

from ros2_wire.errors import MessageUnavailable, RclpyError
from ros2_wire.rmw_zenoh import Durability, History, NodeName, QosProfile, Reliability

__all__ = [
    "DISCOVERY_RANGES",
    "EXTRA",
    "DiscoveryRange",
    "RclpyNode",
    "RclpyPublisher",
    "available_middlewares",
    "check_middleware",
    "import_rclpy",
    "rcl_message",
]

EXTRA = "comau-teleop[ros2]"
"""The optional extra that installs rclpy (ROS 2 Kilted's wheels)."""
DiscoveryRange = Literal["localhost", "subnet", "off", "system_default"]
DISCOVERY_RANGES: tuple[DiscoveryRange, ...] = ("localhost", "subnet", "off", "system_default")
"""``ROS_AUTOMATIC_DISCOVERY_RANGE``'s values (rcl's ``rcl_get_automatic_discovery_range``)."""
RANGE_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
SPIN_TIMEOUT_S = 0.1
"""How long the executor's thread waits for work before it looks whether it should stop."""
_C_LOCATION = re.compile(r",? at /\S+:\d+")
_ENV_LOCK = threading.Lock()
"""The discovery range is an environment variable rcl reads at init: one init at a time."""


def available_middlewares() -> tuple[str, ...]:
    """The rmw implementations the ament index knows: this Python's prefix (the wheels) and
    ``AMENT_PREFIX_PATH`` (a sourced ROS 2)."""
    prefixes = [Path(sys.prefix)]
    prefixes += [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    names: set[str] = set()
    for prefix in prefixes:
        index = prefix / "share" / "ament_index" / "resource_index" / "rmw_typesupport"
        if index.is_dir():
            names.update(p.name for p in index.iterdir() if p.name.startswith("rmw_"))
    names.discard("rmw_implementation")  # the loader itself, not a middleware
    return tuple(sorted(names))


def check_middleware() -> str | None:
    """``RMW_IMPLEMENTATION`` when it is set and installed (None when unset: rcl's default);
    RclpyError when it names a middleware that is not installed (rcl would exit the process)."""
    name = os.environ.get("RMW_IMPLEMENTATION", "").strip()
    if not name:
        return None
    known = available_middlewares()
    if known and name not in known:
        raise RclpyError(
            f"RMW_IMPLEMENTATION={name}: no such ROS 2 middleware here "
            f"(installed: {', '.join(known)})"
        )
    return name


def rcl_message(exc: BaseException) -> str:
    """rcl's error text on one line, without the C source locations it appends (``, at
    /path/node.c:249``); with SROS2 enforced, where the keystore is looked for."""
    text = " ".join(_C_LOCATION.sub("", str(exc)).split())
    if os.environ.get("ROS_SECURITY_ENABLE", "").lower() == "true":
        keystore = os.environ.get("ROS_SECURITY_KEYSTORE") or "unset"
        text += f" (ROS_SECURITY_ENABLE=true, ROS_SECURITY_KEYSTORE {keystore})"
    return text


def import_rclpy() -> Any:
    """rclpy, after `check_middleware`; RclpyError naming the extra when it does not import."""
    check_middleware()
    try:
        import rclpy
    except ImportError as exc:
        raise RclpyError(
            f"rclpy is not importable ({exc}): install the ros2 extra "
            f"(pip install '{EXTRA}') or source a ROS 2 installation"
        ) from exc
    return rclpy


def message_class(type_name: str) -> Any:
    """rclpy's class of ``pkg/msg/Name``; MessageUnavailable when its package does not import."""
    package, _, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as exc:
        raise MessageUnavailable(f"{type_name}: {package} is not importable here") from exc


def rclpy_qos(qos: QosProfile) -> Any:
    """Our QoS as rclpy's (deadline, lifespan and liveliness left at their defaults)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE
        if qos.reliability == Reliability.RELIABLE
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if qos.durability == Durability.TRANSIENT_LOCAL
        else DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_LAST
        if qos.history == History.KEEP_LAST
        else HistoryPolicy.KEEP_ALL,
    )


@contextmanager
def _discovery_range(value: DiscoveryRange | None) -> Iterator[None]:
    """``ROS_AUTOMATIC_DISCOVERY_RANGE`` set while rcl initialises a context (None: as is)."""
    if value is None:
        yield
        return
    with _ENV_LOCK:
        before = os.environ.get(RANGE_VARIABLE)
        os.environ[RANGE_VARIABLE] = value.upper()
        try:
            yield
        finally:
            if before is None:
                os.environ.pop(RANGE_VARIABLE, None)
            else:
                os.environ[RANGE_VARIABLE] = before


class RclpyPublisher:
    """One rclpy publisher of CDR bytes (`publish` takes what `MessageType.encode` gives)."""

    __slots__ = ("_lock", "_publisher", "published", "topic", "type_name")

    def __init__(self, publisher: Any, *, topic: str, type_name: str) -> None:
        self._publisher = publisher
        self._lock = threading.Lock()
        self.topic = topic
        self.type_name = type_name
        self.published = 0

    def publish(self, cdr: bytes) -> int:
        with self._lock:
            self._publisher.publish(cdr)
            self.published += 1
            return self.published


class RclpyNode:
    """One node in its own rclpy context, its executor spinning in a thread of its own (the
    subscriptions' callbacks run there). Opens in `__init__`; `close()` ends it all."""

    def __init__(self, name: NodeName, *, discovery_range: DiscoveryRange | None = None) -> None:
        rclpy = import_rclpy()
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.name = name
        self.discovery_range = discovery_range
        self.middleware = check_middleware() or "default"
        self._context = Context()
        try:
            with _discovery_range(discovery_range):
                self._context.init(domain_id=name.domain_id, initialize_logging=False)
        except Exception as exc:  # rclpy raises RCLError and RuntimeError subclasses
            raise RclpyError(
                f"cannot start ROS 2 (domain {name.domain_id}): {rcl_message(exc)}"
            ) from exc
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        try:
            namespace = name.namespace
            self.node = rclpy.create_node(name.name, namespace=namespace, context=self._context)
            self.middleware = rclpy.get_rmw_implementation_identifier()
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(self.node)
        except Exception as exc:
            self._context.try_shutdown()
            raise RclpyError(
                f"cannot create the ROS 2 node {name.name}: {rcl_message(exc)}"
            ) from exc
        self._thread = threading.Thread(target=self._spin, name="rclpy-executor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        while not self._stop.is_set():
            try:
                self._executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
            except ExternalShutdownException:
                return
            except Exception:  # the context was shut down under the executor: stop spinning
                if not self._context.ok():
                    return
                raise

    def publisher(self, topic: str, type_name: str, qos: QosProfile) -> RclpyPublisher:
        """Declare a publisher of `topic` (resolved in the node's namespace); MessageUnavailable
        when the type's package does not import."""
        cls = message_class(type_name)
        topic = self.name.resolve(topic)
        publisher = self.node.create_publisher(cls, topic, rclpy_qos(qos))
        return RclpyPublisher(publisher, topic=topic, type_name=type_name)

    def subscription(
        self, topic: str, type_name: str, qos: QosProfile, on_message: Callable[[bytes], None]
    ) -> Any:
        """Declare a subscription of `topic`: `on_message(cdr)` per message, in the executor's
        thread; MessageUnavailable when the type's package does not import."""
        cls = message_class(type_name)
        topic = self.name.resolve(topic)
        return self.node.create_subscription(cls, topic, on_message, rclpy_qos(qos), raw=True)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        try:
            self._executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            self._context.try_shutdown()
