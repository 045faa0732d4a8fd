"""A run as an MCAP file of ROS 2 messages (CDR), for Foxglove, PlotJuggler and rosbag2 tools.

Written with `mcap_ros2.writer` (the MCAP project's ROS 2 support); the message definitions are
the ROS 2 Humble ones as `rosbags` ships them, so no ROS installation is needed on either side.

The robot is the one that made the run (`visual.run_files`: the report's ``robot``), described
by its kit (`kits.describe`): its URDF, its six driven joints' names, its postures and floating
base (`visual.body`). Topics (every stamp is the client's monotonic clock, ``t0_ns`` of the
report plus the CSV's ``t_s``, i.e. the tick's release; log time = header stamp):

- ``/joint_states`` ``sensor_msgs/msg/JointState``: measured positions, one message per tick;
- ``/c5g/command`` ``sensor_msgs/msg/JointState``: the interpolator's command, one per tick;
- ``/c5g/target`` ``sensor_msgs/msg/JointState``: the applied target, one per tick;
  names the robot's six driven joints (the Comau's ``joint_1`` .. ``joint_6``, the NAO's arm
  joints ``LShoulderPitch`` ..), radians, velocity and effort empty (the names of the command and
  target topics are the live bridge's, for every robot);
- ``/operator/skeleton`` ``visualization_msgs/msg/MarkerArray``: the operator's stick figure
  (bones, driving arm in red, joints as spheres) in the robot-aligned frame of thesis 4.2.3.3,
  once per packet, stamped at the first tick that applied it (needs the frame log);
- ``/tf`` ``tf2_msgs/msg/TFMessage``: every URDF link relative to its parent, at
  ``TF_RATE_HZ`` (decimated: one tick in ``period / TF_PERIOD_S``), the undriven joints in their
  posture; a robot with a floating base adds ``world`` → ``base_footprint`` (the CSV's floor
  point and heading, on the floor) → its root link (where its foot stands flat): the walk;
- ``/robot_description`` ``std_msgs/msg/String``: the URDF, once, at the first stamp (a 3-D
  panel draws the robot from it and ``/tf``);
- attachments ``client_report.json`` (and ``summary.json`` when the run has one), metadata
  ``run`` (robot, model, mode, period, ticks).
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lpc.kit import RobotDescription
from ros2_wire.markers import OPERATOR_LIFT_M, SKELETON_POINTS_MARKER
from ros2_wire.messages import (
    FOOTPRINT_FRAME,
    WORLD_FRAME,
    joint_state_message,
    skeleton_markers,
    tf_message,
)
from run_files.names import REPORT, SUMMARY
from visual.body import RunBody, describe_run
from visual.errors import VisualError
from visual.run_files import Run
from visual.world import RobotWorld

__all__ = [
    "COMMAND_TOPIC",
    "FOOTPRINT_FRAME",
    "JOINT_STATES_TOPIC",
    "OPERATOR_LIFT_M",
    "ROBOT_DESCRIPTION_TOPIC",
    "SKELETON_POINTS_MARKER",
    "SKELETON_TOPIC",
    "TARGET_TOPIC",
    "TF_TOPIC",
    "WORLD_FRAME",
    "export_mcap",
    "joint_state_message",
    "skeleton_markers",
    "stamps_ns",
    "tf_message",
]

JOINT_STATES_TOPIC = "/joint_states"
COMMAND_TOPIC = "/c5g/command"
TARGET_TOPIC = "/c5g/target"
SKELETON_TOPIC = "/operator/skeleton"
TF_TOPIC = "/tf"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"
TF_PERIOD_S = 0.02
"""/tf at 50 Hz: smooth in a 3-D panel, a tenth of the ticks at 2 ms."""
JOINT_STATE = "sensor_msgs/msg/JointState"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"
NS_PER_S = 1_000_000_000


def _msgdefs() -> dict[str, str]:
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    return {
        name: store.generate_msgdef(name, ros_version=2)[0]
        for name in (JOINT_STATE, MARKER_ARRAY, TF_MESSAGE, STRING)
    }


def stamps_ns(run: Run) -> np.ndarray[Any, np.dtype[np.int64]]:
    """Each tick's stamp (ns): the release on the client's monotonic clock (``t0_ns + t_s``)."""
    t0 = run.report.get("t0_ns")
    base = int(t0) if isinstance(t0, int) else 0
    return base + np.rint(run.t_s * NS_PER_S).astype(np.int64)


def _first_ticks(run: Run) -> Iterator[tuple[int, int]]:
    """(tick, seq) of the first tick that shows each applied seq."""
    seq = run.seq
    changed = np.flatnonzero(np.diff(seq, prepend=0) != 0)
    for tick in changed:
        if seq[tick] != 0:
            yield int(tick), int(seq[tick])


def export_mcap(
    run: Run,
    out: Path,
    *,
    arm: str = "left",
    description: RobotDescription | None = None,
    extra_attachments: Mapping[str, bytes] | None = None,
) -> dict[str, int]:
    """Write `run` to `out`; returns the message count per topic. `description`: the run's
    robot (default: its kit's, `visual.body.describe_run`). VisualError when it cannot."""
    from mcap_ros2.writer import Writer

    description = description if description is not None else describe_run(run)
    body = RunBody(run, description)
    names = description.joint_names
    try:
        urdf = description.urdf_path.read_text(encoding="utf-8")
    except OSError as exc:
        raise VisualError(f"cannot read the URDF {description.urdf_path}: {exc}") from exc
    defs = _msgdefs()
    stamps = stamps_ns(run)
    period_s = run.period_s
    tf_every = max(1, round(TF_PERIOD_S / period_s))
    counts = dict.fromkeys(
        (JOINT_STATES_TOPIC, COMMAND_TOPIC, TARGET_TOPIC, SKELETON_TOPIC, TF_TOPIC,
         ROBOT_DESCRIPTION_TOPIC),
        0,
    )  # fmt: skip
    try:
        stream = out.open("wb")
    except OSError as exc:
        raise VisualError(f"cannot write {out}: {exc.strerror}") from exc
    with stream, RobotWorld(description) as world:
        writer = Writer(stream)
        joint_state = writer.register_msgdef(JOINT_STATE, defs[JOINT_STATE])
        markers = writer.register_msgdef(MARKER_ARRAY, defs[MARKER_ARRAY])
        tf = writer.register_msgdef(TF_MESSAGE, defs[TF_MESSAGE])
        text = writer.register_msgdef(STRING, defs[STRING])
        first = int(stamps[0])
        writer.write_message(
            ROBOT_DESCRIPTION_TOPIC, text, {"data": urdf}, log_time=first, publish_time=first
        )
        counts[ROBOT_DESCRIPTION_TOPIC] += 1
        skeleton_at = {tick: seq for tick, seq in _first_ticks(run) if seq in run.frames}
        for tick in range(run.ticks):
            ns = int(stamps[tick])
            for topic, values in (
                (JOINT_STATES_TOPIC, run.meas),
                (COMMAND_TOPIC, run.cmd),
                (TARGET_TOPIC, run.target),
            ):
                writer.write_message(
                    topic,
                    joint_state,
                    joint_state_message(ns, values[tick], (), names),
                    log_time=ns,
                    publish_time=ns,
                    sequence=tick,
                )
                counts[topic] += 1
            seq = skeleton_at.get(tick)
            if seq is not None:
                writer.write_message(
                    SKELETON_TOPIC,
                    markers,
                    skeleton_markers(ns, run.frames[seq], arm),
                    log_time=ns,
                    publish_time=ns,
                    sequence=seq,
                )
                counts[SKELETON_TOPIC] += 1
            if tick % tf_every == 0:
                world.set_body(body.at(tick))
                writer.write_message(
                    TF_TOPIC, tf, tf_message(ns, world), log_time=ns, publish_time=ns, sequence=tick
                )
                counts[TF_TOPIC] += 1
        writer.add_attachment(
            first,
            first,
            REPORT,
            "application/json",
            json.dumps(run.report, indent=2).encode(),
        )
        summary = run.folder / SUMMARY
        if summary.exists():
            writer.add_attachment(first, first, SUMMARY, "application/json", summary.read_bytes())
        for name, data in (extra_attachments or {}).items():
            writer.add_attachment(first, first, name, "application/octet-stream", data)
        writer.add_metadata(
            "run",
            {
                "robot": run.robot,
                "model": description.name,
                "mode": run.mode,
                "period_s": f"{period_s:g}",
                "ticks": str(run.ticks),
                "driving_arm": arm,
                "tf_rate_hz": f"{1.0 / (tf_every * period_s):g}",
            },
        )
        writer.finish()  # type: ignore[no-untyped-call]
    return counts
