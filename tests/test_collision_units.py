"""The collision monitor's parts: the scene file, the distances, the look-ahead, eq. 5.1, the
cycle, and the command's errors."""

from __future__ import annotations

import contextlib
import json
import math
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from c5g_client.kit import describe
from c5g_client.profile import RobotProfile, load_profile
from collision.cli import main
from collision.distance import CollisionWorld
from collision.errors import SceneError
from collision.law import LawSettings, Trend, next_override, trend_of
from collision.lookahead import LookAhead
from collision.monitor import OverrideMonitor
from collision.scene import BUNDLED_SCENE, Scene, load_scene
from protocol.state import OVERRIDE_SIZE, StateMessage, StateModality, encode_state
from tests.conftest import free_port

LAW = LawSettings(d_min_m=0.05, d_max_m=0.30)
DT_S = 0.02


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(data))
    return path


# --- the scene file


def test_the_bundled_scene_has_a_table_and_a_pillar() -> None:
    scene = load_scene(BUNDLED_SCENE)
    assert [o.name for o in scene.obstacles] == ["table", "pillar"]
    assert [o.type for o in scene.obstacles] == ["box", "capsule"]


@pytest.mark.parametrize(
    ("obstacle", "field"),
    [
        ({"type": "box", "center_m": [0, 0, 0], "half_extents_m": [0.1, -0.1, 0.1]},
         "obstacles.0.box.half_extents_m.1"),
        ({"type": "sphere", "center_m": [0, 0, "x"], "radius_m": 0.1},
         "obstacles.0.sphere.center_m.2"),
        ({"type": "sphere", "center_m": [0, 0, 0], "radius_m": 0.0},
         "obstacles.0.sphere.radius_m"),
        ({"type": "capsule", "from_m": [0, 0, 0], "to_m": [0, 0, 0], "radius_m": 0.1},
         "obstacles.0.capsule"),
        ({"type": "cone", "center_m": [0, 0, 0]}, "obstacles.0"),
        ({"type": "sphere", "center_m": [0, 0, 0], "radius_m": 0.1, "colour": "red"},
         "obstacles.0.sphere.colour"),
    ],
)  # fmt: skip
def test_a_bad_field_is_a_scene_error_naming_the_file_and_the_field(
    tmp_path: Path, obstacle: dict[str, object], field: str
) -> None:
    path = write(tmp_path, {"obstacles": [obstacle]})
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert field in message
    assert "\n" not in message


def test_every_bad_field_is_named(tmp_path: Path) -> None:
    path = write(tmp_path, {"obstacles": [
        {"type": "sphere", "center_m": [0, 0, 0], "radius_m": -1},
        {"type": "box", "center_m": [0, 0], "half_extents_m": [1, 1, 1]},
    ]})  # fmt: skip
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert "obstacles.0.sphere.radius_m" in message
    assert "obstacles.1.box.center_m" in message


def test_duplicate_names_and_unreadable_files_are_scene_errors(tmp_path: Path) -> None:
    ball = {"name": "a", "type": "sphere", "center_m": [0, 0, 0], "radius_m": 0.1}
    with pytest.raises(SceneError, match="unique: a"):
        load_scene(write(tmp_path, {"obstacles": [ball, ball]}))
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(SceneError, match="not valid JSON"):
        load_scene(tmp_path / "bad.json")


def test_unnamed_obstacles_are_named_after_type_and_index() -> None:
    scene = Scene.model_validate(
        {"obstacles": [{"type": "sphere", "center_m": [0, 0, 0], "radius_m": 0.1}]}
    )
    assert scene.obstacles[0].name == "sphere_0"


# --- distances


def sphere_above_flange(profile: RobotProfile, gap_m: float) -> Scene:
    """A ball straight above the flange of the zero pose (flange at z = 1.78207 m)."""
    return Scene.model_validate({"obstacles": [
        {"name": "ball", "type": "sphere", "center_m": [0.02, 0.0, 1.9 + gap_m], "radius_m": 0.1},
    ]})  # fmt: skip


def test_distance_is_inf_beyond_d_max_and_falls_as_the_obstacle_nears(
    profile: RobotProfile,
) -> None:
    zero = np.zeros(6)
    with CollisionWorld(describe(profile), sphere_above_flange(profile, 1.0), d_max_m=0.3) as world:
        assert math.isinf(world.nearest(zero).distance_m)
    distances = []
    for gap in (0.25, 0.15, 0.05):
        with CollisionWorld(
            describe(profile), sphere_above_flange(profile, gap), d_max_m=0.3
        ) as world:
            near = world.nearest(zero)
            assert near.obstacle == "ball"
            distances.append(near.distance_m)
    assert distances[0] > distances[1] > distances[2]
    assert distances[0] - distances[1] == pytest.approx(0.10, abs=1e-6)


def test_a_capsule_is_laid_from_end_to_end(profile: RobotProfile) -> None:
    """A horizontal bar 0.2 m above the flange, across it: the distance is the same wherever
    along the bar the flange is (the bar is long)."""
    scene = Scene.model_validate({"obstacles": [{"name": "bar", "type": "capsule",
        "from_m": [0.02, -1.0, 2.1], "to_m": [0.02, 1.0, 2.1], "radius_m": 0.05}]})  # fmt: skip
    with CollisionWorld(describe(profile), scene, d_max_m=0.5) as world:
        straight = world.nearest(np.zeros(6)).distance_m
        turned = world.nearest(np.array([0.3, 0, 0, 0, 0, 0])).distance_m
    assert straight == pytest.approx(turned, abs=0.02)
    assert 0.0 < straight < 0.3


# --- the look-ahead


def test_a_faster_robot_stops_farther(profile: RobotProfile) -> None:
    ahead = LookAhead(describe(profile), 0.05)
    zero = np.zeros(6)
    slow = ahead.stopping_distance_rad(np.full(6, 0.2), zero, 1.0)
    fast = ahead.stopping_distance_rad(np.full(6, 1.0), zero, 1.0)
    assert np.all(fast > slow)
    # At least the plain braking distance v²/(2·a_brake) at half the acceleration limit.
    assert np.all(fast >= 1.0 / (2 * 0.5 * profile.max_acceleration_rad_s2))


def test_a_robot_without_an_acceleration_limit_looks_ahead_over_the_latency_only() -> None:
    """The NAO's constant speed: no braking ramp, at most its speed over the latency."""
    from nao_client.kit import describe as describe_nao

    nao = describe_nao()
    ahead = LookAhead(nao, 0.05)
    reach = ahead.stopping_distance_rad(np.full(6, 0.5), np.zeros(6), 1.0)
    np.testing.assert_allclose(reach, np.array(nao.max_velocity_rad_s) * 0.05)
    q = np.array(nao.home_rad)
    stop = ahead.stop_configuration(q, np.full(6, 0.5), np.zeros(6), q, 1.0)
    assert np.all(np.isfinite(stop))


def test_a_standing_joint_looks_ahead_towards_its_target_never_past_it(
    profile: RobotProfile,
) -> None:
    ahead = LookAhead(describe(profile), 0.05)
    q = profile.home_rad.copy()
    target = q + np.array([0.001, -0.5, 0, 0, 0, 0])
    stop = ahead.stop_configuration(q, np.zeros(6), np.zeros(6), target, 1.0)
    assert stop[0] == pytest.approx(target[0])  # the gap is smaller than the reach
    assert target[1] < stop[1] < q[1]
    np.testing.assert_array_equal(stop[2:], q[2:])


# --- eq. 5.1


def test_beyond_d_max_a_full_override_stays_and_a_lower_one_rises() -> None:
    assert next_override(LAW, 100.0, math.inf, Trend.STEADY, DT_S) == 100.0
    assert next_override(LAW, 40.0, 0.5, Trend.STEADY, DT_S) == pytest.approx(42.0)
    assert next_override(LAW, 100.0, 0.5, Trend.APPROACHING, DT_S) == 100.0


def test_approaching_inside_d_max_scales_the_previous_override() -> None:
    # (0.175 - 0.05) / (0.30 - 0.05) = 0.5
    assert next_override(LAW, 80.0, 0.175, Trend.APPROACHING, DT_S) == pytest.approx(40.0)


def test_inside_d_min_the_robot_stops_unless_it_moves_away() -> None:
    assert next_override(LAW, 80.0, 0.04, Trend.APPROACHING, DT_S) == 0.0
    assert next_override(LAW, 80.0, 0.04, Trend.STEADY, DT_S) == 0.0
    assert next_override(LAW, 0.0, 0.04, Trend.RECEDING, DT_S) == pytest.approx(2.0)


def test_moving_away_is_never_slowed_and_rises_linearly_to_full() -> None:
    pct = 10.0
    for _ in range(60):
        new = next_override(LAW, pct, 0.1, Trend.RECEDING, DT_S)
        assert new >= pct
        pct = new
    assert pct == 100.0


def test_moving_along_at_a_constant_distance_keeps_the_override() -> None:
    assert next_override(LAW, 55.0, 0.2, Trend.STEADY, DT_S) == 55.0


def test_trend_needs_more_than_round_off() -> None:
    assert trend_of(0.2, 0.2 - 1e-6) is Trend.STEADY
    assert trend_of(0.2, 0.19) is Trend.APPROACHING
    assert trend_of(0.2, 0.21) is Trend.RECEDING
    assert trend_of(math.inf, 0.2) is Trend.APPROACHING


# --- the cycle


def state(q: np.ndarray, v: np.ndarray, target: np.ndarray, tick: int) -> StateMessage:
    return StateMessage(
        tick=tick, release_ns=tick * 2_000_000, seq=1, modality=StateModality.CRCOPEN_POS_ABSOLUTE,
        holding=False, faulted=False, link_up=True, override_pct=100.0, deadline_misses=0,
        measured_rad=tuple(q), commanded_rad=tuple(q), velocity_rad_s=tuple(v),
        target_rad=tuple(target),
    )  # fmt: skip


def test_a_robot_heading_for_an_obstacle_is_slowed_and_one_leaving_it_is_not(
    profile: RobotProfile,
) -> None:
    """The zero pose, a ball 0.1 m above the flange: leaning back (joint 2 < 0) takes the
    flange's edge away from it, leaning forward brings it nearer."""
    scene = sphere_above_flange(profile, 0.0)
    with CollisionWorld(describe(profile), scene, d_max_m=0.3) as world:
        monitor = OverrideMonitor(world, LookAhead(describe(profile), 0.05), LAW)
        q = np.zeros(6)
        back = np.array([0.0, -0.3, 0, 0, 0, 0])
        result = monitor.cycle(state(q, back, back, 10), DT_S)  # moving back at 0.3 rad/s
        assert result.trend is Trend.RECEDING
        assert result.override_pct == 100.0  # never slowed
        forward = np.array([0.0, 0.4, 0, 0, 0, 0])
        result = monitor.cycle(state(q, np.zeros(6), forward, 20), DT_S)  # standing, going on
        assert result.trend is Trend.APPROACHING
        assert result.override_pct < 100.0


# --- the command


def test_bad_flags_are_usage_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["--client", "nohostport"]) == 2
    assert "HOST:PORT" in capsys.readouterr().err
    assert main(["--client", "127.0.0.1:5", "--d-min-m", "0.4", "--d-max-m", "0.3"]) == 2
    assert "d-min" in capsys.readouterr().err
    assert main(["--client", "127.0.0.1:5", "--scene", str(tmp_path / "none.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("c5g-collision: error: ") and err.count("\n") == 1


def test_a_client_that_is_not_there_is_a_one_line_failure(
    capsys: pytest.CaptureFixture[str],
) -> None:
    port = free_port()
    assert main(["--client", f"127.0.0.1:{port}", "--connect-timeout-s", "0"]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("c5g-collision: error: cannot connect to the state stream")


def test_a_peer_that_is_not_a_state_stream_is_a_one_line_failure(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(1)
        port = listener.getsockname()[1]

        def talk() -> None:
            peer, _ = listener.accept()
            with peer:
                peer.sendall(b"\x09" * 300)  # version 9: not a state stream this reader knows
                peer.recv(1)

        thread = threading.Thread(target=talk, daemon=True)
        thread.start()
        code = main(["--client", f"127.0.0.1:{port}", "--no-status",
                     "--report", str(tmp_path / "r.json")])  # fmt: skip
        thread.join(timeout=5)
    assert code == 1
    assert "not a state stream" in capsys.readouterr().err
    assert json.loads((tmp_path / "r.json").read_text())["cycles"] == 0


def test_the_live_line_and_the_report_of_a_short_stream(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A peer streams 40 states (0.4 s at 100 Hz) of a robot standing at home, reads the
    overrides, then closes: the monitor shows its live line, ends normally and reports."""
    profile = load_profile()
    home = profile.home_rad
    received = bytearray()
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(1)
        port = listener.getsockname()[1]

        def stream() -> None:
            peer, _ = listener.accept()
            with peer:
                peer.settimeout(0.005)
                for k in range(40):
                    peer.sendall(encode_state(state(home, np.zeros(6), home, k * 5)))
                    time.sleep(0.01)
                    with contextlib.suppress(TimeoutError):
                        received.extend(peer.recv(4096))

        thread = threading.Thread(target=stream, daemon=True)
        thread.start()
        code = main(["--client", f"127.0.0.1:{port}", "--status",
                     "--report", str(tmp_path / "r.json")])  # fmt: skip
        thread.join(timeout=5)
    assert code == 0
    err = capsys.readouterr().err
    assert "override 100.0 %" in err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["states"] == 40
    assert report["cycles"] > 5
    assert report["end"] == "stream closed by the client"
    assert report["time_below_100_s"] == 0.0
    assert set(report["cycle_time_us"]) >= {"p50", "p99"}
    assert len(received) >= OVERRIDE_SIZE and len(received) % OVERRIDE_SIZE == 0
