"""The wrist's figures (`measurement.wrist`) and the ik run's (`measurement.ik_run`): on arrays
worked out by hand, and on the bundled motion capture (deterministic, no clock)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from c5g_client.profile import load_profile
from measurement.ik_run import flange_following, flange_mm
from measurement.latency import SendRecords
from measurement.wrist import (
    figures_of,
    wrist_error_deg,
    wrist_figures,
    wrist_jumps,
    wrist_stream,
)
from teleop_server.sources import DEFAULT_BVH_PATH
from teleop_server.wrist import wrist_direction

BAND = 10.0


def rows(*wrists: tuple[float, float]) -> np.ndarray:
    """Joint rows with the given (q4, q5) in degrees, the other joints 0."""
    q = np.zeros((len(wrists), 6))
    q[:, 3:5] = np.radians(wrists)
    return q


def hands(*wrists: tuple[float, float]) -> np.ndarray:
    """u that the wrists (degrees) point exactly."""
    return np.array([wrist_direction(*np.radians(w)) for w in wrists])


def test_a_jump_is_a_change_over_45_degrees_at_a_bend_over_twice_the_band() -> None:
    values = rows((0.0, 30.0), (50.0, 30.0), (50.0, 30.0), (100.0, 15.0), (140.0, 15.0))
    u = hands((0.0, 30.0), (50.0, 30.0), (50.0, 30.0), (100.0, 15.0), (140.0, 15.0))
    # 0 -> 50 at 30° counts; 50 -> 100 lands at a bend of 15° (within twice the band): not a
    # jump; 100 -> 140 is 40°.
    assert wrist_jumps(values, u, BAND) == 1
    u[1] = np.nan  # a frame without a hand counts for nothing
    assert wrist_jumps(values, u, BAND) == 0


def test_the_wrist_error_is_the_angle_to_the_hand_outside_the_band() -> None:
    values = rows((20.0, 30.0), (20.0, 35.0), (0.0, 5.0), (0.0, 40.0))
    u = hands((20.0, 30.0), (20.0, 30.0), (90.0, 8.0), (0.0, 40.0))
    u[3] = np.nan
    error = wrist_error_deg(values, u, BAND)
    assert error == pytest.approx([0.0, 5.0], abs=1e-9)  # the band's row and the NaN row out


def test_figures_give_jumps_per_minute_and_the_error_percentiles() -> None:
    values = rows(*[(float(k), 40.0) for k in range(60)])
    figures = figures_of(values, hands(*[(float(k), 41.0) for k in range(60)]), duration_s=2.0,
                         band_deg=BAND)  # fmt: skip
    assert figures.jumps == 0 and figures.jumps_per_min == 0.0
    assert figures.error_p50_deg == pytest.approx(1.0) == figures.error_p99_deg
    assert figures.as_dict()["error_deg"]["max"] == pytest.approx(1.0)


@pytest.fixture(scope="module")
def mocap_streams() -> dict[str, object]:
    return {w: wrist_stream(str(DEFAULT_BVH_PATH), wrist=w) for w in ("thesis", "continuous")}


def test_on_the_motion_capture_the_continuous_wrist_is_exact_and_never_jumps(
    mocap_streams: dict[str, object],
) -> None:
    """The bundled take, unfiltered: the thesis's wrist jumps and points the hand tens of degrees
    off; the continuous one does neither."""
    thesis = wrist_figures(mocap_streams["thesis"])  # type: ignore[arg-type]
    continuous = wrist_figures(mocap_streams["continuous"])  # type: ignore[arg-type]
    assert thesis.jumps > 0 and thesis.error_p99_deg is not None and thesis.error_p99_deg > 30.0
    assert continuous.jumps == 0
    assert continuous.error_max_deg is not None and continuous.error_max_deg < 1e-6
    assert continuous.error_frames > 400  # the take's hand is bent most of the time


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
