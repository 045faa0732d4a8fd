"""The synthetic operator: deterministic, smooth, plausible, exactly as long as asked."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from teleop_server.errors import SourceError
from teleop_server.skeleton import JOINT_NAMES, SkeletonFrame
from teleop_server.sources import SyntheticConfig, SyntheticSource, open_source
from teleop_server.sources.recordings.synthetic import (
    CYCLE_S,
    FOREARM_M,
    HAND_LENGTH_M,
    UPPER_ARM_M,
)


def _stack(frames: list[SkeletonFrame]) -> np.ndarray:
    return np.array([[f.joints[name] for name in JOINT_NAMES] for f in frames])


def _take(seed: int, count: int, rate_hz: float = 30.0) -> list[SkeletonFrame]:
    source = SyntheticSource(SyntheticConfig(seed=seed, rate_hz=rate_hz))
    return list(itertools.islice(source.frames(), count))


def test_same_seed_gives_identical_frames() -> None:
    np.testing.assert_array_equal(_stack(_take(5, 200)), _stack(_take(5, 200)))


def test_different_seeds_differ() -> None:
    a, b = _stack(_take(1, 200)), _stack(_take(2, 200))
    assert np.max(np.abs(a - b)) > 0.05


def test_restartable_from_the_first_frame() -> None:
    source = SyntheticSource(SyntheticConfig(seed=3, duration_s=1.0))
    np.testing.assert_array_equal(_stack(list(source.frames())), _stack(list(source.frames())))


def test_frame_times_are_k_over_rate() -> None:
    frames = _take(0, 50, rate_hz=1000.0)
    assert [f.t_s for f in frames] == [k / 1000.0 for k in range(50)]


@pytest.mark.parametrize(
    ("duration_s", "rate_hz"),
    [(1.0, 30.0), (1.01, 30.0), (2.5, 1000.0), (0.0, 30.0), (0.02, 100.0)],
)
def test_finite_duration_gives_round_duration_times_rate_frames(
    duration_s: float, rate_hz: float
) -> None:
    source = open_source("synthetic", duration_s=duration_s, rate_hz=rate_hz)
    assert sum(1 for _ in source.frames()) == round(duration_s * rate_hz)


def test_runs_forever_without_a_duration() -> None:
    frames = list(itertools.islice(open_source("synthetic", rate_hz=1.0).frames(), 100))
    assert len(frames) == 100
    assert frames[-1].t_s == 99.0  # more than three cycles


def test_bad_rate_is_a_source_error() -> None:
    with pytest.raises(SourceError, match="rate_hz"):
        open_source("synthetic", rate_hz=0.0)


@pytest.mark.parametrize("seed", [4, 11])
def test_motion_is_smooth(seed: int) -> None:
    """Bounded second differences over a whole cycle: no point accelerates beyond 4 m/s^2.

    At 100 Hz a velocity jump of only 4 cm/s between two frames would break the bound.
    """
    rate_hz = 100.0
    points = _stack(_take(seed, int(CYCLE_S * rate_hz) + 1, rate_hz))
    acceleration = np.diff(points, n=2, axis=0) * rate_hz**2
    velocity = np.diff(points, axis=0) * rate_hz
    assert np.max(np.linalg.norm(acceleration, axis=-1)) < 4.0
    assert np.max(np.linalg.norm(velocity, axis=-1)) < 2.5
    # and it moves: the driving hand travels more than a metre over a cycle
    hand = JOINT_NAMES.index("left_hand")
    assert np.sum(np.linalg.norm(velocity[:, hand], axis=-1)) / rate_hz > 1.0


def test_starts_from_rest_and_repeats_every_cycle() -> None:
    source = SyntheticSource(SyntheticConfig(seed=9))
    a, b = source.frame_at(CYCLE_S * 2), source.frame_at(CYCLE_S * 3)
    for name in JOINT_NAMES:
        np.testing.assert_allclose(a.joints[name], b.joints[name], atol=1e-9)
    # frame 0 is the centre pose whatever the seed: the calibration pose of joint 2
    first = [SyntheticSource(SyntheticConfig(seed=s)).frame_at(0.0) for s in (0, 1)]
    for name in JOINT_NAMES:
        np.testing.assert_allclose(first[0].joints[name], first[1].joints[name])


def test_skeleton_is_a_plausible_adult_in_front_of_the_camera() -> None:
    frames = _take(6, 900)
    first = frames[0].joints
    assert set(first) == set(JOINT_NAMES)
    np.testing.assert_allclose(first["neck"][[0, 2]], [0.0, 2.5], atol=1e-9)
    assert first["left_shoulder"][0] > 0.0 > first["right_shoulder"][0]  # facing the camera
    assert first["head"][1] < first["neck"][1] < first["torso"][1] < first["left_foot"][1]
    assert 1.5 < first["left_foot"][1] - first["head"][1] < 1.8
    for frame in frames:
        j = frame.joints
        for side in ("left", "right"):
            assert np.linalg.norm(j[f"{side}_elbow"] - j[f"{side}_shoulder"]) == pytest.approx(
                UPPER_ARM_M
            )
            assert np.linalg.norm(j[f"{side}_wrist"] - j[f"{side}_elbow"]) == pytest.approx(
                FOREARM_M
            )
            tip = np.linalg.norm(j[f"{side}_fingertip"] - j[f"{side}_wrist"])
            assert tip == pytest.approx(HAND_LENGTH_M)
        assert 2.0 < j["neck"][2] < 3.0


def _noisy(noise_mm: float, count: int = 300, seed: int = 4) -> np.ndarray:
    source = SyntheticSource(SyntheticConfig(seed=seed, noise_mm=noise_mm, duration_s=count / 30))
    return _stack(list(source.frames()))


def test_no_noise_by_default_and_zero_noise_is_the_smooth_motion() -> None:
    assert SyntheticConfig().noise_mm == 0.0
    source = SyntheticSource(SyntheticConfig(seed=4))
    smooth = _stack([source.frame_at(k / 30.0) for k in range(300)])
    np.testing.assert_array_equal(_noisy(0.0), smooth)


def test_noise_is_seeded_gaussian_of_the_given_sigma_on_every_point() -> None:
    """10 mm: every coordinate of every point moves, the differences to the smooth motion have
    a standard deviation of 10 mm and a mean near 0; the same seed gives the same noise."""
    difference = _noisy(10.0) - _noisy(0.0)
    assert np.all(difference != 0.0)
    assert np.std(difference) == pytest.approx(0.010, rel=0.05)
    assert abs(np.mean(difference)) < 0.001
    np.testing.assert_array_equal(_noisy(10.0), _noisy(10.0))
    assert (
        np.max(np.abs(_noisy(10.0) - _noisy(10.0, seed=5) - (_noisy(0.0) - _noisy(0.0, seed=5))))
        > 0
    )


def test_negative_noise_is_refused() -> None:
    with pytest.raises(SourceError, match="noise_mm"):
        SyntheticConfig(noise_mm=-1.0)
    with pytest.raises(SourceError, match="noise_mm"):
        open_source("synthetic", noise_mm=float("nan"))
