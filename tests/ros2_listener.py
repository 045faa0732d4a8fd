"""A ROS 2 observer for the tests, run as its own process: a zenoh peer that subscribes to every
data key of one domain, as an rmw_zenoh subscriber would, and decodes with rosbags' own
``ROS2_LYRICAL`` typestore (independent of the bridge's carried definitions and encoder).

    python -m tests.ros2_listener --connect tcp/127.0.0.1:7447 --seconds 5 --out FILE.jsonl

One JSON line per sample: key, ROS type (from the key), attachment (seq, stamp, gid hex), the
decoded message as plain JSON, receive time. The liveliness tokens seen are lines of kind
"token". ``robot_description`` is also read through an advanced subscriber with history, as
rmw_zenoh reads a transient-local topic, so a latched message that was published before this
process started is seen (lines with "history": true).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {
            k: _plain(getattr(value, k)) for k in value.__dataclass_fields__ if k != "__msgtype__"
        }
    if isinstance(value, bytes):
        return value.hex()
    return value


def ros_type(dds_name: str) -> str:
    package, kind, _, short = dds_name.split("::")
    return f"{package}/{kind}/{short.rstrip('_')}"


def main(argv: Sequence[str] | None = None) -> int:
    import zenoh
    import zenoh.ext
    from rosbags.typesys import Stores, get_typestore

    parser = argparse.ArgumentParser(description="Record what a ROS 2 subscriber would see.")
    parser.add_argument("--connect", required=True)
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--seconds", type=float, required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--config", default=None, help="a zenoh config file instead")
    args = parser.parse_args(argv)
    store = get_typestore(Stores.ROS2_LYRICAL)
    config = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("connect/endpoints", json.dumps([args.connect]))
    config.insert_json5("listen/endpoints", "[]")
    config.insert_json5("scouting/multicast/enabled", "false")
    lock = threading.Lock()
    out = open(args.out, "w", encoding="utf-8")  # noqa: SIM115

    def write(record: dict[str, Any]) -> None:
        with lock:
            out.write(json.dumps(record) + "\n")

    def on_sample(sample: Any, history: bool = False) -> None:
        key = str(sample.key_expr)
        parts = key.split("/")
        record: dict[str, Any] = {"kind": "sample", "key": key, "t_recv_ns": time.time_ns()}
        if history:
            record["history"] = True
        try:
            type_name = ros_type(parts[-2])
            record["type"] = type_name
            record["type_hash"] = parts[-1]
            attachment = sample.attachment
            if attachment is not None:
                seq, stamp, gid = zenoh.ext.z_deserialize(
                    tuple[zenoh.ext.Int64, zenoh.ext.Int64, list[zenoh.ext.UInt8]], attachment
                )
                record["attachment"] = {"seq": seq, "stamp_ns": stamp, "gid": bytes(gid).hex()}
            payload = sample.payload.to_bytes()
            record["cdr_header"] = payload[:4].hex()
            record["message"] = _plain(store.deserialize_cdr(payload, type_name))
        except Exception as exc:  # a test tool: record what could not be read
            record["error"] = repr(exc)
        write(record)

    session = zenoh.open(config)
    tokens = session.liveliness().declare_subscriber(
        f"@ros2_lv/{args.domain}/**",
        lambda s: write(
            {"kind": "token", "key": str(s.key_expr), "put": str(s.kind) == "SampleKind.PUT"}
        ),
        history=True,
    )
    data = session.declare_subscriber(f"{args.domain}/**", on_sample)
    latched = zenoh.ext.declare_advanced_subscriber(
        session,
        f"{args.domain}/**/std_msgs::msg::dds_::String_/*",
        lambda s: on_sample(s, history=True),
        history=zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=1),
        subscriber_detection=True,
    )
    print("listening", file=sys.stderr, flush=True)
    time.sleep(args.seconds)
    latched.undeclare()
    data.undeclare()
    tokens.undeclare()
    session.close()
    out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
