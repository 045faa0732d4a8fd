"""The NAO stream: `a` packets per frame through the filter, `w` packets on change and at least
once a second, commands from gestures and from timed utterances (with the repeat answer)."""

from __future__ import annotations

import io
import math
import time

import numpy as np
import pytest

from protocol import Mode
from skeleton.axes import to_camera_frame
from teleop_server.filters.value_filter import FilterSettings
from teleop_server.nao.commands import REPEAT_ANSWER, SpokenLine
from teleop_server.nao.pipeline import KEEPALIVE_S, NaoPipeline
from teleop_server.nao.spoken import SpokenFeed
from teleop_server.nao.walk import WalkSpeeds
from teleop_server.skeleton import SkeletonFrame

NECK = np.array([-2.5, 0.0, 0.35])
RATE_HZ = 30.0
SPEEDS = WalkSpeeds()


def body(t_s: float, shift: tuple[float, float, float] = (0.0, 0.0, 0.0), *, arms: bool = True):
    """An operator with hanging arms, the neck shifted (forward, left, up), at time t."""
    neck = NECK + np.asarray(shift)
    points = {
        "neck": neck,
        "left_shoulder": neck + np.array([0, 0.2, 0]),
        "right_shoulder": neck - np.array([0, 0.2, 0]),
    }
    if arms:
        for side, y in (("left", 0.2), ("right", -0.2)):
            points[f"{side}_elbow"] = neck + np.array([0, y, -0.28])
            points[f"{side}_hand"] = neck + np.array([0, y, -0.55])
    return SkeletonFrame(t_s=t_s, joints={k: to_camera_frame(v) for k, v in points.items()})


def pipeline(lines: tuple[SpokenLine, ...] = (), said: list[str] | None = None) -> NaoPipeline:
    sink = said if said is not None else []
    return NaoPipeline(
        filter=FilterSettings(kind="none"), spoken=SpokenFeed(lines), say=sink.append
    )


def modes(packets) -> list[Mode]:
    return [mode for mode, _ in packets]


def test_first_frame_sends_arms_then_the_crouched_still_walk_state() -> None:
    packets = pipeline().packets(body(0.0))
    assert modes(packets) == [Mode.ARM_ANGLES, Mode.WALKING]
    assert packets[0][1] == pytest.approx((math.pi / 2, 0, 0, math.pi / 2, 0, 0), abs=1e-9)
    assert packets[1][1] == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_walk_packet_repeats_once_a_second_and_arms_every_frame() -> None:
    nao = pipeline()
    sent = [modes(nao.packets(body(k / RATE_HZ))) for k in range(91)]  # 3 s
    assert all(m[0] is Mode.ARM_ANGLES for m in sent)
    walk_frames = [k for k, m in enumerate(sent) if Mode.WALKING in m]
    assert walk_frames == [0, 30, 60, 90]
    assert KEEPALIVE_S == 1.0


def test_frames_without_a_skeleton_still_carry_the_walk_keepalive() -> None:
    nao = pipeline()
    nao.packets(body(0.0))
    empty = SkeletonFrame(t_s=0.0, joints={})
    sent = [modes(nao.packets(SkeletonFrame(t_s=k / RATE_HZ, joints={}))) for k in range(1, 31)]
    assert sent[-1] == [Mode.WALKING]
    assert sum(len(m) for m in sent) == 1
    assert nao.packets(empty) == ()


def test_spoken_commands_at_their_time_and_the_repeat_answer() -> None:
    said: list[str] = []
    lines = (
        SpokenLine(t_s=0.5, text="altxatu"),
        SpokenLine(t_s=1.0, text="aurrera joan", confidence=0.5),
        SpokenLine(t_s=1.5, text="gelditu", confidence=0.1),
        SpokenLine(t_s=2.0, text="kaixo"),
    )
    nao = pipeline(lines, said)
    walk = {}
    for k in range(75):
        for mode, values in nao.packets(body(k / RATE_HZ)):
            if mode is Mode.WALKING:
                walk[k] = values
    assert walk[15] == (0.0, 0.0, 0.0, 1.0, 0.0, 0.0)  # 0.5 s: stands up
    assert walk[30] == (SPEEDS.forward_m_s, 0.0, 0.0, 1.0, 0.0, 0.0)  # 1.0 s: walks
    assert sorted(walk) == [0, 15, 30, 60]  # the declined "stop" changes nothing
    assert said == [REPEAT_ANSWER, REPEAT_ANSWER]
    assert nao.counts.spoken_obeyed == 2
    assert nao.counts.spoken_repeat == 2


def test_gestures_crouch_then_stand_stands_the_robot_then_a_step_walks() -> None:
    nao = pipeline()
    script = [(0.0, 0.0, 0.0)] * 5 + [(0.0, 0.0, -0.4)] * 5 + [(0.0, 0.0, 0.0)] * 5
    script += [(0.4, 0.0, 0.0)] * 5 + [(0.0, 0.0, 0.0)] * 5
    walk = []
    for k, shift in enumerate(script):
        walk += [v for m, v in nao.packets(body(k / RATE_HZ, shift)) if m is Mode.WALKING]
    assert walk == [
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),  # start: crouched
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0),  # crouched and stood up again: stands
        (SPEEDS.forward_m_s, 0.0, 0.0, 1.0, 0.0, 0.0),  # a step forward
        (0.0, 0.0, 0.0, 1.0, 0.0, 0.0),  # back on the mark
    ]


def test_a_step_while_crouched_does_not_walk() -> None:
    nao = pipeline()
    for k in range(10):
        nao.packets(body(k / RATE_HZ, (0.4, 0.0, 0.0)))
    assert nao.state.to_values() == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_a_looped_source_keeps_the_stream_clock_going() -> None:
    nao = pipeline((SpokenLine(t_s=1.2, text="stand up"),))
    for k in range(30):
        nao.packets(body(k / RATE_HZ))
    for k in range(10):  # the source starts again at t = 0
        nao.packets(body(k / RATE_HZ))
    assert nao.state.standing


def test_stdin_feed_reads_lines_as_they_come_and_skips_bad_ones() -> None:
    feed = SpokenFeed.from_stream(io.StringIO("0 altxatu\nnonsense\n0.5 eseri @ 0.9\n"))
    deadline = time.monotonic() + 5.0
    got: list[SpokenLine] = []
    while len(got) < 2 and time.monotonic() < deadline:
        got += feed.due(10.0)
        time.sleep(0.01)
    assert [line.text for line in got] == ["altxatu", "eseri"]
