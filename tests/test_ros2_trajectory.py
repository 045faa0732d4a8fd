"""A JointTrajectory as the robot's targets in time (`teleop_server.sources.ros2.trajectory`): the
joint names matched to the robot's, the points' due times, every rule that rejects one."""

from __future__ import annotations

from typing import Any

import pytest

from ros2_wire import types
from teleop_server.sources.ros2.trajectory import NS_PER_S, TrajectoryRejected, plan

JOINTS = tuple(f"joint_{j}" for j in range(1, 7))
MONO_NS = 5 * NS_PER_S
WALL_NS = 1_800_000_000 * NS_PER_S
MTYPE = types.message_type(types.JOINT_TRAJECTORY)


def message(
    names: list[str],
    points: list[tuple[list[float], float]],
    *,
    stamp_ns: int = 0,
) -> Any:
    """A JointTrajectory encoded as on the wire and decoded as the source decodes it."""
    fields = {
        "header": {
            "stamp": {"sec": stamp_ns // NS_PER_S, "nanosec": stamp_ns % NS_PER_S},
            "frame_id": "",
        },
        "joint_names": names,
        "points": [
            {
                "positions": positions,
                "velocities": [],
                "accelerations": [],
                "effort": [],
                "time_from_start": {
                    "sec": int(t_s),
                    "nanosec": round((t_s - int(t_s)) * NS_PER_S),
                },
            }
            for positions, t_s in points
        ],
    }
    return types.decode(types.JOINT_TRAJECTORY, MTYPE.encode(fields))


def planned(msg: Any) -> Any:
    return plan(msg, JOINTS, received_mono_ns=MONO_NS, received_wall_ns=WALL_NS)


def test_each_point_is_due_at_its_time_from_start_after_arrival() -> None:
    points = [([0.1 * i] * 6, 0.5 * i) for i in range(1, 4)]
    trajectory = planned(message(list(JOINTS), points))
    assert [p.due_ns for p in trajectory.points] == [
        MONO_NS + NS_PER_S // 2,
        MONO_NS + NS_PER_S,
        MONO_NS + 3 * NS_PER_S // 2,
    ]
    assert [p.positions_rad for p in trajectory.points] == [tuple(v) for v, _ in points]


def test_joint_names_in_another_order_are_put_in_the_robot_s_order() -> None:
    names = ["joint_6", "joint_5", "joint_4", "joint_3", "joint_2", "joint_1"]
    trajectory = planned(message(names, [([6.0, 5.0, 4.0, 3.0, 2.0, 1.0], 1.0)]))
    assert trajectory.points[0].positions_rad == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def test_an_unknown_joint_rejects_the_trajectory_naming_it() -> None:
    names = [*JOINTS[:5], "elbow"]
    with pytest.raises(TrajectoryRejected, match=r"unknown joints \['elbow'\]") as caught:
        planned(message(names, [([0.0] * 6, 1.0)]))
    assert caught.value.kind == "joint_names"
    assert "missing joints ['joint_6']" in str(caught.value)


def test_a_missing_joint_rejects_the_trajectory_naming_it() -> None:
    with pytest.raises(TrajectoryRejected, match=r"missing joints \['joint_6'\]"):
        planned(message(list(JOINTS[:5]), [([0.0] * 5, 1.0)]))


def test_a_repeated_joint_rejects_the_trajectory() -> None:
    with pytest.raises(TrajectoryRejected, match="repeated joints"):
        planned(message([*JOINTS, "joint_1"], [([0.0] * 7, 1.0)]))


def test_a_point_without_a_position_per_joint_is_rejected() -> None:
    with pytest.raises(TrajectoryRejected, match="point 1 has 5 positions") as caught:
        planned(message(list(JOINTS), [([0.0] * 6, 1.0), ([0.0] * 5, 2.0)]))
    assert caught.value.kind == "bad_point"


def test_a_non_finite_position_is_rejected() -> None:
    with pytest.raises(TrajectoryRejected) as caught:
        planned(message(list(JOINTS), [([0.0] * 5 + [float("nan")], 1.0)]))
    assert caught.value.kind == "non_finite"


@pytest.mark.parametrize("times", [(1.0, 1.0), (2.0, 1.0)])
def test_times_that_do_not_increase_are_rejected(times: tuple[float, float]) -> None:
    with pytest.raises(TrajectoryRejected) as caught:
        planned(message(list(JOINTS), [([0.0] * 6, t) for t in times]))
    assert caught.value.kind == "bad_times"


def test_a_stamp_in_the_future_starts_the_trajectory_then() -> None:
    msg = message(list(JOINTS), [([0.0] * 6, 0.5)], stamp_ns=WALL_NS + 2 * NS_PER_S)
    assert planned(msg).points[0].due_ns == MONO_NS + 5 * NS_PER_S // 2


def test_points_already_due_by_a_past_stamp_are_due_at_once() -> None:
    points = [([0.0] * 6, 0.5), ([0.1] * 6, 3.0)]
    msg = message(list(JOINTS), points, stamp_ns=WALL_NS - NS_PER_S)
    assert [p.due_ns for p in planned(msg).points] == [MONO_NS, MONO_NS + 2 * NS_PER_S]


def test_a_trajectory_without_points_is_empty_it_stops_the_one_in_progress() -> None:
    assert planned(message(list(JOINTS), [])).points == ()
