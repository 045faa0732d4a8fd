"""The continuous wrist (SPEC section 4, `teleop_server.comau.wrist`): properties over arbitrary
hand directions and paths (hypothesis), and the regression cases of the thesis wrist's jumps.

Directions are written as the hand's bend `ψ'` from the forearm and its azimuth `φ` about it,
`u = (sin ψ' cos φ, sin ψ' sin φ, cos ψ')` in the robot's forearm frame (`ForearmFrame`). The
frame-level cases check the retargeter's values by the robot's full forward kinematics
(`tests.arm_fk`): the flange's z along the operator's hand.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from c5g_client.profile import load_profile
from skeleton.vectors import DEGENERATE_NORM_M, Vec3, angle_between_rad
from teleop_server.comau.pipeline import TargetPipeline
from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.comau.wrist import (
    ContinuousWrist,
    ForearmFrame,
    WristLimits,
    WristSettings,
    comau_wrist_limits,
)
from teleop_server.filters.value_filter import FilterSettings
from tests.arm_fk import angle_deg, flange_z, forearm_axis
from tests.test_retarget import pose

LIMITS = comau_wrist_limits()
BAND = math.radians(10.0)
Q4_MAX = math.radians(210.0)
Q5_MAX = math.radians(130.0)
EXACT_RAD = 1e-9
JUMP = math.radians(45.0)
WRIST_FORWARD = (0.52, 0.2, 0.0)


def wrist_direction(q4_rad: float, q5_rad: float) -> Vec3:
    """`w(q4, q5) = (sin q5 cos q4, sin q5 sin q4, cos q5)`: where the wrist points the hand, in
    the forearm frame of the module docstring of `teleop_server.comau.wrist`."""
    s5 = math.sin(q5_rad)
    return (s5 * math.cos(q4_rad), s5 * math.sin(q4_rad), math.cos(q5_rad))


def bend_rad(u: Vec3) -> float:
    """The hand's angle from the forearm axis, from `u`, in [0, π]."""
    return math.atan2(math.hypot(u[0], u[1]), u[2])


def direction(bend: float, azimuth: float) -> tuple[float, float, float]:
    """u of a hand bent by `bend` at `azimuth` about the forearm."""
    s = math.sin(bend)
    return (s * math.cos(azimuth), s * math.sin(azimuth), math.cos(bend))


def new_wrist(band: float = BAND) -> ContinuousWrist:
    return ContinuousWrist(singular_band_rad=band, limits=LIMITS)


def wrist_of(path: Sequence[tuple[float, float, float]]) -> tuple[ContinuousWrist, np.ndarray]:
    wrist = new_wrist()
    return wrist, np.array([wrist.step(u) for u in path])


def in_limits(q: np.ndarray) -> bool:
    return bool(np.all(np.abs(q[:, 0]) <= Q4_MAX + 1e-12) and np.all(np.abs(q[:, 1]) <= Q5_MAX))


bends = st.floats(min_value=0.0, max_value=math.pi, allow_nan=False)
azimuths = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)
directions = st.tuples(bends, azimuths).map(lambda ba: direction(*ba))
histories = st.lists(directions, min_size=0, max_size=8)


# Properties.


OUTSIDE = st.floats(min_value=BAND * (1.0 + 1e-9), max_value=Q5_MAX)
"""Bends outside the band (one exactly on its edge may round into it)."""


@given(histories, OUTSIDE, azimuths)
def test_outside_the_band_the_wrist_points_the_operators_way(
    history: list[tuple[float, float, float]], bend: float, azimuth: float
) -> None:
    """Whatever came before, w(q4, q5) of the output is the operator's u (to rounding), inside
    joints 4 and 5's limits."""
    wrist, _ = wrist_of(history)
    u = direction(bend, azimuth)
    q4, q5 = wrist.step(u)
    assert angle_between_rad(wrist_direction(q4, q5), u) < EXACT_RAD
    assert abs(q4) <= Q4_MAX and abs(q5) <= Q5_MAX


@given(histories, st.floats(min_value=Q5_MAX, max_value=math.pi), azimuths)
def test_a_hand_bent_beyond_joint_5_is_followed_as_far_as_it_goes(
    history: list[tuple[float, float, float]], bend: float, azimuth: float
) -> None:
    """Bent further than joint 5's 130°: joint 5 at its limit, the error the excess."""
    wrist, _ = wrist_of(history)
    u = direction(bend, azimuth)
    q4, q5 = wrist.step(u)
    assert abs(q5) == Q5_MAX
    assert angle_between_rad(wrist_direction(q4, q5), u) == pytest.approx(bend - Q5_MAX, abs=1e-9)


@st.composite
def smooth_paths(draw: st.DrawFn) -> list[tuple[float, float, float]]:
    """A hand moving by at most 2° a frame, 10 to 120 frames, its bend kept above 21°."""
    bend = draw(st.floats(min_value=math.radians(21.0), max_value=math.radians(125.0)))
    azimuth = draw(azimuths)
    path = []
    for _ in range(draw(st.integers(min_value=10, max_value=120))):
        d_bend = draw(st.floats(min_value=-1.0, max_value=1.0)) * math.radians(1.4)
        d_turn = draw(st.floats(min_value=-1.0, max_value=1.0)) * math.radians(1.4)
        bend = min(max(bend + d_bend, math.radians(21.0)), math.radians(125.0))
        azimuth += d_turn / math.sin(bend)  # an arc of at most 1.4° across the forearm
        path.append(direction(bend, azimuth))
    return path


@settings(max_examples=60)
@given(smooth_paths())
def test_outside_the_band_the_output_never_jumps_but_where_joint_4s_limit_forces_it(
    path: list[tuple[float, float, float]],
) -> None:
    """A hand moving smoothly outside twice the band: joints 4 and 5 move by less than 45° a
    frame, except at a branch change forced by joint 4's limit, which is then exactly
    (q4 ∓ π, −q5) of the continuous wrist and keeps joint 4 within π of where it was."""
    wrist = new_wrist()
    previous = wrist.step(path[0])
    for u in path[1:]:
        forced = wrist.forced
        q4, q5 = wrist.step(u)
        step4, step5 = abs(q4 - previous[0]), abs(q5 - previous[1])
        if wrist.forced > forced:
            assert step4 <= math.pi
            assert abs(abs(q4 - previous[0]) - math.pi) < math.radians(10.0)
            assert q5 * previous[1] < 0.0
        else:
            assert step4 < JUMP and step5 < JUMP
        previous = (q4, q5)


@given(st.floats(min_value=-4.0, max_value=4.0), st.floats(min_value=-3.0, max_value=3.0))
def test_q4_plus_or_minus_pi_and_minus_q5_point_the_same_way(q4: float, q5: float) -> None:
    w = wrist_direction(q4, q5)
    for other in (wrist_direction(q4 + math.pi, -q5), wrist_direction(q4 - math.pi, -q5)):
        assert angle_between_rad(w, other) < 1e-12


@given(histories, histories, OUTSIDE, azimuths)
def test_two_histories_reach_a_direction_on_one_branch_or_the_other(
    first: list[tuple[float, float, float]],
    second: list[tuple[float, float, float]],
    bend: float,
    azimuth: float,
) -> None:
    """Two wrists that came different ways to the same hand: (q4, q5) equal, or
    (q4 ± π, −q5), up to a turn of joint 4."""
    u = direction(bend, azimuth)
    a4, a5 = wrist_of(first)[0].step(u)
    b4, b5 = wrist_of(second)[0].step(u)
    if abs(a5 - b5) < 1e-9:
        assert math.remainder(a4 - b4, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-9)
    else:
        assert a5 == pytest.approx(-b5, abs=1e-9)
        assert math.remainder(a4 - b4 - math.pi, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-9)


@given(histories, st.floats(min_value=0.0, max_value=BAND, exclude_max=True), azimuths)
def test_the_band_holds_joint_4(
    history: list[tuple[float, float, float]], bend: float, azimuth: float
) -> None:
    """Inside the band joint 4 keeps its value; joint 5 is the hand's bend in joint 4's plane,
    within the band of the hand."""
    wrist, _ = wrist_of(history)
    q4_before, _ = wrist.value
    q4, q5 = wrist.step(direction(bend, azimuth))
    assert q4 == q4_before
    assert abs(q5) <= bend + 1e-12
    assert angle_between_rad(wrist_direction(q4, q5), direction(bend, azimuth)) <= bend + 1e-12


# Regression cases.


def test_a_hand_crossing_the_plane_where_eq_4_12_switched_sign() -> None:
    """A hand bent 45° swinging through h · (a × s) = 0 (azimuth ±90°: sideways to the arm's
    plane): eq. 4.12 flips q5 from +45° to -45° there; the continuous wrist turns joint 4
    smoothly through 90° with joint 5 at +45°."""
    path = [direction(math.radians(45.0), math.radians(a)) for a in np.linspace(60.0, 120.0, 31)]
    wrist, q = wrist_of(path)
    assert np.degrees(np.abs(np.diff(q, axis=0))).max() < 3.0
    assert np.degrees(q[:, 1]) == pytest.approx(np.full(31, 45.0))
    assert np.degrees(q[[0, -1], 0]) == pytest.approx([60.0, 120.0])
    assert wrist.forced == 0


def frame_of_hand(direction_robot: Sequence[float], wrist_point: Sequence[float] = WRIST_FORWARD):
    d = np.asarray(direction_robot, dtype=float)
    d /= np.linalg.norm(d)
    w = np.asarray(wrist_point, dtype=float)
    return pose(
        left_hand=tuple(w + 0.08 * d), left_wrist=tuple(w), left_fingertip=tuple(w + 0.18 * d)
    )


@pytest.mark.parametrize("wrist", ["thesis", "continuous"])
def test_a_hand_crossing_the_planes_where_eqs_4_10_and_4_12_switched(wrist: str) -> None:
    """The arm forward, the hand bent 45° turning about the forearm from up (over the arm's
    plane) through sideways to down and back round the other side, in 1° steps:
    D = (cos 45°, -sin 45° sin φ, sin 45° cos φ), φ from 0 to 170° and back to -170°. The
    thesis's joints 4 and 5 jump where its cases switch (both where the hand crosses the level,
    φ = ±90°: eq. 4.10's hand up or down, eq. 4.12's side of the arm's plane); the continuous
    wrist moves by the step of the hand and points the flange along the hand exactly (full
    FK)."""
    retargeter = Retargeter(RetargetConfig(mode="joints", wrist=wrist))  # type: ignore[arg-type]
    rows = []
    errors = []
    for phi in np.radians(np.r_[np.arange(0.0, 170.0, 1.0), np.arange(170.0, -171.0, -1.0)]):
        s = math.sin(math.radians(45.0))
        d = (math.cos(math.radians(45.0)), -s * math.sin(phi), s * math.cos(phi))
        q = retargeter.step(frame_of_hand(d))
        assert q is not None
        rows.append((q[3], q[4]))
        errors.append(angle_deg(flange_z(q), d))
    steps = np.degrees(np.abs(np.diff(rows[1:], axis=0))).max(axis=0)
    if wrist == "thesis":
        assert steps.max() > 45.0
    else:
        assert steps.max() < 2.5
        assert max(errors) < 1e-7


def test_a_hand_circling_its_forearm_changes_branch_at_joint_4s_limit() -> None:
    """A hand bent 40° circling its forearm three times, 2° a frame: joint 4 follows the
    azimuth up to its +210° limit, then changes branch (q4 - 180°, -q5) and goes on; the
    wrist points the hand exactly at every frame and never leaves the limits. A flip unwinds
    half a turn (a 2π turn of joint 4 would unwind a whole one, at twice the travel and twice
    the largest error on the way), so a hand that keeps circling flips every half turn."""
    path = [direction(math.radians(40.0), math.radians(a)) for a in np.arange(0.0, 1080.0, 2.0)]
    wrist, q = wrist_of(path)
    assert in_limits(q)
    for (q4, q5), u in zip(q, path, strict=True):
        assert angle_between_rad(wrist_direction(q4, q5), u) < EXACT_RAD
    changes = np.flatnonzero(np.abs(np.diff(q[:, 0])) > JUMP)
    assert wrist.forced == len(changes) > 0
    for k in changes:
        assert math.degrees(q[k, 0]) > 205.0
        assert math.degrees(q[k + 1, 0] - q[k, 0]) == pytest.approx(-180.0 + 2.0)
        assert q[k + 1, 1] == pytest.approx(-q[k, 1])
    # After a change joint 4 winds again from about +30° on the other branch: the next one
    # comes 180° of azimuth (90 frames) later.
    assert np.diff(changes) == pytest.approx(np.full(len(changes) - 1, 90))


def test_a_hand_circling_its_forearm_near_the_band_changes_branch_inside_it() -> None:
    """A hand circling on a cone that passes within 5° of the forearm once a turn (its axis
    20° off the forearm, 15° wide, four turns): the branch changes happen where the wrist is
    nearly straight, through the band (joint 4 held, then the branch nearer the middle of joint
    4's stroke), none is forced, and joint 4 never moves by more than 45° in a frame outside
    twice the band."""
    axis = np.array(direction(math.radians(20.0), 0.0))
    other = np.cross(axis, (0.0, 0.0, 1.0))
    other /= np.linalg.norm(other)
    third = np.cross(axis, other)
    cone = math.radians(15.0)
    path = [
        tuple(math.cos(cone) * axis + math.sin(cone) * (math.cos(t) * other + math.sin(t) * third))
        for t in np.radians(np.arange(0.0, 1440.0, 2.0))
    ]
    wrist, q = wrist_of(path)
    assert wrist.forced == 0
    assert in_limits(q)
    bend = np.array([bend_rad(u) for u in path])
    step = np.abs(np.diff(q[:, 0]))
    assert np.all(step[bend[1:] > 2 * BAND] < JUMP)
    assert np.abs(q[:, 0]).max() < math.radians(180.0)


def test_a_straight_wrist_holds_joint_4_and_a_hand_goes_through_onto_the_other_branch() -> None:
    """The hand bent 30° at azimuth 50°, straightening through the singularity (the forearm's
    own direction) and bending on to 30° at azimuth 230°: joint 4 stays at 50° throughout,
    joint 5 goes from +30° through 0 to -30° in steps of the hand's; a straight hand
    (u = â exactly) gives joint 5 = 0."""
    path = [direction(math.radians(b), math.radians(50.0)) for b in range(30, 0, -1)]
    path += [(0.0, 0.0, 1.0)]
    path += [direction(math.radians(b), math.radians(230.0)) for b in range(1, 31)]
    wrist, q = wrist_of(path)
    assert np.degrees(q[:, 0]) == pytest.approx(np.full(len(path), 50.0))
    assert math.degrees(q[30, 1]) == 0.0
    assert np.degrees(q[[0, -1], 1]) == pytest.approx([30.0, -30.0])
    assert np.degrees(np.abs(np.diff(q[:, 1]))).max() == pytest.approx(1.0)
    assert wrist.forced == 0


def test_noise_inside_the_band_does_not_move_joint_4() -> None:
    """A nearly straight hand whose azimuth the tracker's noise swings every way: joint 4 holds."""
    rng = np.random.default_rng(5)
    wrist = new_wrist()
    wrist.step(direction(math.radians(40.0), math.radians(-70.0)))
    for _ in range(200):
        bend = rng.uniform(0.0, math.radians(9.9))
        q4, q5 = wrist.step(direction(bend, rng.uniform(-math.pi, math.pi)))
        assert q4 == pytest.approx(math.radians(-70.0))
        assert abs(q5) <= bend


# The retargeter and the pipeline.


def test_the_retargeter_uses_the_continuous_wrist_by_default() -> None:
    """The hand bent up 45° at a wrist straight ahead of the neck; the same hand bent sideways to
    the left: the forearm points along the reach (neck to hand point), the flange along the hand,
    and joint 5 bends by the angle between them (up to the branch's sign). The thesis's eqs.
    4.9-4.12 give other values."""
    ahead = (0.52, 0.0, 0.0)
    for d in ((1.0, 0.0, 1.0), (1.0, 1.0, 0.0)):
        q = Retargeter(RetargetConfig(mode="joints")).step(frame_of_hand(d, ahead))
        assert q is not None
        reach = np.add(ahead, 0.08 * np.asarray(d) / np.linalg.norm(d))
        assert angle_deg(forearm_axis(q), reach) < 1e-9
        assert angle_deg(flange_z(q), d) < 1e-9
        assert abs(math.degrees(q[4])) == pytest.approx(angle_deg(reach, d), abs=1e-9)
    thesis = Retargeter(RetargetConfig(mode="joints", wrist="thesis"))
    sideways = thesis.step(frame_of_hand((1.0, 1.0, 0.0)))
    assert sideways is not None
    assert np.degrees(sideways[3:5]) == pytest.approx([-45.0, 45.0], abs=1e-9)


def test_frames_without_a_hand_hold_the_wrist() -> None:
    """No fingertip, a zero-length hand: joints 4 and 5 keep the previous frame's. (The arm
    along the shoulder line no longer matters: the wrist works in the robot's forearm frame.)"""
    retargeter = Retargeter(RetargetConfig(mode="joints"))
    first = retargeter.step(frame_of_hand((1.0, 1.0, 0.0)))
    assert first is not None
    side = (0.0, 0.72, 0.0)
    for points in (
        {"left_hand": (0.6, 0.2, 0.0), "left_wrist": WRIST_FORWARD},
        {
            "left_hand": (0.6, 0.2, 0.0),
            "left_wrist": WRIST_FORWARD,
            "left_fingertip": WRIST_FORWARD,
        },
    ):
        q = retargeter.step(pose(**points))
        assert q is not None and q[3:5] == first[3:5]
    q = retargeter.step(
        pose(left_hand=(0.0, 0.8, 0.0), left_wrist=side, left_fingertip=(0.1, 0.85, 0.1))
    )
    assert q is not None and angle_deg(flange_z(q), (0.1, 0.13, 0.1)) < 1e-9


def test_the_unwrapping_leaves_the_continuous_wrist_as_it_is() -> None:
    """A hand circling its forearm through the server's pipeline without a filter: joints 4 and
    5 are the retargeter's own (every step within pi, numpy.unwrap keeps them)."""
    pipeline = TargetPipeline(RetargetConfig(mode="joints"), filter=FilterSettings(kind="none"))
    retargeter = Retargeter(RetargetConfig(mode="joints"))
    s = math.sin(math.radians(40.0))
    for phi in np.radians(np.arange(0.0, 1080.0, 5.0)):
        d = (math.cos(math.radians(40.0)), -s * math.sin(phi), s * math.cos(phi))
        frame = frame_of_hand(d)
        result = pipeline.process(frame)
        own = retargeter.step(frame)
        assert result is not None and own is not None
        assert result[1][3:5] == own[3:5]


def test_the_wrist_limits_are_the_comau_profiles() -> None:
    profile = load_profile()
    assert (
        WristLimits(
            q4_min_rad=float(profile.position_min_rad[3]),
            q4_max_rad=float(profile.position_max_rad[3]),
            q5_min_rad=float(profile.position_min_rad[4]),
            q5_max_rad=float(profile.position_max_rad[4]),
        )
        == LIMITS
    )


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-2.9, 2.9),
    st.floats(-1.4, 2.6),
    st.floats(-2.9, 0.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)
def test_hand_in_forearm_puts_the_flange_on_the_hand_by_the_robots_kinematics(
    q1: float, q2: float, q3: float, hx: float, hy: float, hz: float
) -> None:
    """For any arm (q1, q2, q3) and hand h: the wrist angles of `u` (q5 = acos u_z, q4 its
    azimuth) point the flange's z, by the full forward kinematics, along h."""
    h = (hx, hy, hz)
    length = math.sqrt(hx * hx + hy * hy + hz * hz)
    assume(length == 0.0 or length > 2.0 * DEGENERATE_NORM_M)
    u = ForearmFrame.comau().hand_in_forearm(q1, q2, q3, h)
    if length == 0.0:
        assert u is None
        return
    assert u is not None
    q4, q5 = math.atan2(u[1], u[0]), math.acos(max(-1.0, min(1.0, u[2])))
    assert angle_deg(flange_z((q1, q2, q3, q4, q5, 0.0)), h) < 1e-6


@pytest.mark.parametrize("band_deg", [-1.0, 45.5, math.inf, math.nan])
def test_a_band_outside_0_to_45_degrees_is_refused(band_deg: float) -> None:
    with pytest.raises(ValueError, match="wrist_singular_deg"):
        RetargetConfig(mode="joints", wrist_singular_deg=band_deg)


# The server's flags and configuration file.


def test_the_server_takes_the_wrist_from_its_flags_and_its_file(tmp_path: Path) -> None:
    """`--wrist`, `--wrist-singular-deg`, the `[wrist]` table and its shorthand; the pipeline
    the server builds uses them."""
    from teleop_server.assembly import build_pipeline
    from teleop_server.cli import COMMAND_LINE

    assert COMMAND_LINE.parse([]).config.wrist == WristSettings()
    config = COMMAND_LINE.parse(["--wrist", "thesis", "--wrist-singular-deg", "5"]).config
    assert config.wrist == WristSettings(kind="thesis", singular_deg=5.0)
    path = tmp_path / "server.toml"
    path.write_text('wrist = "thesis"\n')
    assert COMMAND_LINE.parse(["--config", str(path)]).config.wrist.kind == "thesis"
    path.write_text("[wrist]\nsingular_deg = 20\n")
    config = COMMAND_LINE.parse(["--config", str(path)]).config
    assert config.wrist == WristSettings(kind="continuous", singular_deg=20.0)
    pipeline = build_pipeline(config)
    assert isinstance(pipeline, TargetPipeline)
    assert pipeline.config.wrist == "continuous" and pipeline.config.wrist_singular_deg == 20.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--wrist", "elbow"], "--wrist: invalid choice"),
        (["--wrist-singular-deg", "50"], "--wrist-singular-deg: must be a finite number"),
        (["--wrist-singular-deg", "nan"], "--wrist-singular-deg: must be a finite number"),
    ],
)
def test_a_bad_wrist_flag_is_a_usage_error_naming_it(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from teleop_server.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
