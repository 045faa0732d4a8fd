"""The arm error (`measurement.analysis.arm_error`, SPEC 4), the robot's following at its best delay
(`measurement.analysis.arm_follow`) and the ik run's figures (`measurement.demo.ik_run`): on arrays
worked out by hand, checked against the robot's full forward kinematics, and on the bundled motion
capture and the synthetic operator (deterministic, no clock)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from c5g_client.profile import load_profile
from measurement.analysis.arm_error import (
    arm_axes,
    arm_figures,
    hand_error_deg,
    out_of_limits,
    reach_error_deg,
    wrist_jumps,
)
from measurement.analysis.arm_follow import robot_following
from measurement.analysis.arm_stream import arm_stream, stream_figures
from measurement.analysis.latency import SendRecords
from measurement.demo.ik_run import flange_following, flange_mm
from teleop_server.sources import DEFAULT_BVH_PATH
from tests.arm_fk import flange_z, forearm_axis

BAND = 10.0


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6))
def test_the_axes_are_the_full_forward_kinematics(q: list[float]) -> None:
    forearm, flange = arm_axes(np.array([q]))
    assert forearm[0] == pytest.approx(forearm_axis(q), abs=1e-12)
    assert flange[0] == pytest.approx(flange_z(q), abs=1e-12)


def test_the_errors_are_the_angles_to_the_reach_and_the_hand() -> None:
    """q = (0, 0, -90°, 0, 90°, 0): the forearm forward (+x), the flange down. A reach 30° up
    is 30° off; a hand forward is 90° off the flange; a NaN row has no error; with mirror the
    reach's y is negated first."""
    q = np.radians([[0.0, 0.0, -90.0, 0.0, 90.0, 0.0]] * 3)
    reach = np.array([[1.0, 0.0, math.tan(math.radians(30.0))], [0.0, 1.0, 0.0], [np.nan] * 3])
    hand = np.array([[0.0, 0.0, -2.0], [1.0, 0.0, 0.0], [np.nan] * 3])
    assert reach_error_deg(q, reach)[:2] == pytest.approx([30.0, 90.0])
    assert np.isnan(reach_error_deg(q, reach)[2])
    assert hand_error_deg(q, hand)[:2] == pytest.approx([0.0, 90.0])
    left = np.radians([[-90.0, 0.0, -90.0, 0.0, 0.0, 0.0]])  # the forearm to the left (+y)
    assert reach_error_deg(left, [[0.0, 1.0, 0.0]]) == pytest.approx([0.0])
    assert reach_error_deg(left, [[0.0, -1.0, 0.0]], mirror=True) == pytest.approx([0.0])


def test_a_jump_is_a_change_over_45_degrees_with_the_hand_over_twice_the_band_off() -> None:
    """The forearm forward; hands bent 30° (far from the band) and 15° (within twice it)."""
    q = np.radians(
        [[0.0, 0.0, -90.0, q4, q5, 0.0] for q4, q5 in ((0, 30), (50, 30), (50, 30), (100, 15))]
    )
    _, flange = arm_axes(q)
    assert wrist_jumps(q, flange, band_deg=BAND) == 1  # 0 -> 50 at 30°; 50 -> 100 lands at 15°
    flange[1] = np.nan  # a frame without a hand counts for nothing
    assert wrist_jumps(q, flange, band_deg=BAND) == 0


def test_rows_outside_the_joint_limits_are_counted() -> None:
    q = np.radians([[0, 0, -90, 0, 0, 0], [0, 0, -175, 0, 0, 0], [171, 0, 5, 0, 0, 0]])
    assert out_of_limits(q) == 2


def test_figures_give_percentiles_rms_and_jumps_per_minute() -> None:
    q = np.radians([[0.0, 0.0, -90.0, 0.0, 40.0, 0.0]] * 60)
    forearm, flange = arm_axes(q)
    tilt = np.radians(np.arange(60) / 10.0)  # 0 .. 5.9°
    reach = forearm + np.stack((0 * tilt, 0 * tilt, np.tan(tilt)), axis=1)
    figures = arm_figures(q, reach, flange, duration_s=2.0, band_deg=BAND)
    assert figures.reach is not None and figures.hand is not None
    assert figures.reach.max_deg == pytest.approx(5.9)
    assert figures.reach.p50_deg == pytest.approx(2.95)
    assert figures.hand.max_deg == pytest.approx(0.0, abs=1e-9)
    assert figures.jumps == 0 and figures.jumps_per_min == 0.0 and figures.out_of_limits == 0
    assert figures.as_dict()["reach_error_deg"]["rms"] == pytest.approx(
        math.sqrt(np.mean(np.degrees(tilt) ** 2))
    )


def test_the_robots_delay_is_found_and_its_error_there_is_its_shape() -> None:
    """A robot whose joints are the operator's 120 ms late: at zero delay it is off, at the best
    delay (120 ms, to the 10 ms step) it is exact."""
    period_s, ticks = 0.002, 3000
    t = np.arange(ticks) * period_s
    q = np.zeros((ticks, 6))
    q[:, 0] = np.radians(40.0) * np.sin(2 * math.pi * 0.4 * t)
    q[:, 2] = np.radians(-90.0 + 30.0 * np.sin(2 * math.pi * 0.3 * t))
    q[:, 4] = np.radians(45.0)
    reach, hand = arm_axes(q)
    late = np.vstack([np.tile(q[0], (60, 1)), q[:-60]])
    following = robot_following(late, reach, hand, period_s=period_s, max_delay_s=1.0)
    assert following.reach_delay_ms == pytest.approx(120.0)
    assert following.hand_delay_ms == pytest.approx(120.0)
    assert following.reach is not None and following.reach.rms_deg < 1e-6
    assert following.reach_rms_at_zero_deg is not None and following.reach_rms_at_zero_deg > 5.0


@pytest.fixture(scope="module")
def mocap_streams() -> dict[str, object]:
    return {w: arm_stream(str(DEFAULT_BVH_PATH), wrist=w) for w in ("thesis", "continuous")}


def test_on_the_motion_capture_the_robot_points_along_the_operator(
    mocap_streams: dict[str, object],
) -> None:
    """The bundled take, unfiltered: the continuous wrist's flange points along the hand on
    every frame, the forearm along the reach outside the shoulder band, no value outside the
    joint limits; the thesis's wrist points the hand tens of degrees off."""
    thesis = stream_figures(mocap_streams["thesis"])  # type: ignore[arg-type]
    continuous = stream_figures(mocap_streams["continuous"])  # type: ignore[arg-type]
    assert thesis.hand is not None and thesis.hand.p95_deg > 30.0
    assert continuous.hand is not None and continuous.hand.max_deg < 1e-6
    assert continuous.reach is not None and continuous.reach.p95_deg < 1e-6
    assert continuous.reach.max_deg <= 2 * 10.0  # inside the shoulder band: twice the band
    assert continuous.out_of_limits == 0


@pytest.mark.parametrize("mirror", [False, True])
def test_on_the_synthetic_operator_the_mapping_follows_within_the_bands(mirror: bool) -> None:
    """One cycle with 10 mm of noise: the reach and the hand are followed exactly on 95 % of the
    frames and within twice the band on all; fewer than 0.5 % of the values are outside the
    joint limits. Mirrored, the same against the mirrored operator."""
    stream = arm_stream("synthetic", duration_s=30.0, noise_mm=10.0, mirror=mirror)
    figures = stream_figures(stream)
    assert figures.reach is not None and figures.hand is not None
    assert figures.reach.p95_deg < 1.0 and figures.hand.p95_deg < 2.0
    assert figures.reach.max_deg <= 20.0 and figures.hand.max_deg <= 20.0
    assert figures.out_of_limits <= 0.005 * figures.frames


def test_flange_following_finds_the_delay_the_freeze_and_the_jump() -> None:
    """A robot whose flange is the operator's target 60 ms late, then frozen for 0.5 s while the
    operator moves on, then back with a jump: the lag is 60 ms, the longest stretch 0.5 s and
    the largest step of the target the distance it jumped."""
    profile = load_profile()
    period_s, ticks = 0.002, 3000
    t_s = np.arange(ticks) * period_s
    # The operator: the calibration pose's flange moving 0.1 m along y and back.
    home = profile.home_rad
    q = np.tile(home, (ticks, 1))
    q[:, 0] = np.radians(15.0) * np.sin(2 * math.pi * 0.5 * t_s)
    operator = flange_mm(q, profile.geometry)
    delay = 30  # ticks: 60 ms
    meas = np.vstack([np.tile(q[0], (delay, 1)), q[:-delay]])
    # One packet every 16 ticks, frame_ns = tick start; the robot applies each at once except
    # in a freeze from 1.0 s to 1.5 s.
    frames = np.arange(0, ticks, 16)
    send = SendRecords(
        seq=np.arange(1, frames.size + 1, dtype=np.int64),
        frame_ns=(frames * 2_000_000).astype(np.int64),
        sent_ns=(frames * 2_000_000 + 1000).astype(np.int64),
    )
    applied_seq = np.searchsorted(frames, np.arange(ticks), side="right").astype(np.int64)
    frozen = (t_s >= 1.0) & (t_s < 1.5)
    first_frozen = int(np.flatnonzero(frozen)[0])
    applied_seq[frozen] = applied_seq[first_frozen - 1]
    figures = flange_following(
        t_s=t_s, seq=applied_seq, target_rad=q, meas_rad=meas,
        tick_ns=(np.arange(ticks) * 2_000_000).astype(np.int64), send=send,
        targets_mm=operator[frames], geometry=profile.geometry, period_s=period_s,
        from_tick=0, max_lag_ticks=200,
    )  # fmt: skip
    assert figures.lag_ms == pytest.approx(60.0, abs=2 * 16 * period_s * 1e3)
    assert figures.longest_stretch_s == pytest.approx(0.5 + 16 * period_s, abs=16 * period_s)
    jump = np.linalg.norm(operator[int(1.5 / period_s)] - operator[first_frozen - 1])
    assert figures.largest_target_step_mm == pytest.approx(jump, rel=0.05)
