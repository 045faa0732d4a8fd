"""`teleop-demo` end to end: two real processes for a few seconds, the files and the JSON keys.

Timing figures are whatever this machine gives: they are checked for presence, never for value.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from lpc.report import PERCENTILE_KEYS
from measurement.demo import cli as demo
from measurement.demo import pair as demo_pair
from measurement.processes import console_script

DEMO = console_script("teleop-demo")
RUN_TIMEOUT_S = 120


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*DEMO, *args], capture_output=True, text=True, timeout=RUN_TIMEOUT_S, check=False
    )


@pytest.mark.slow
def test_a_short_demo_writes_every_file_and_the_summary(tmp_path: Path) -> None:
    out = tmp_path / "run"
    done = _run("--duration", "3", "--out", str(out))
    assert done.returncode == 0, done.stderr
    # A clean client run says nothing on stderr: its log is there, maybe empty.
    assert (out / demo.CLIENT_STDERR).is_file()
    for name in (
        demo.SERVER_STDERR, demo.REPORT, demo.TRAJECTORY, demo.SEND_LOG,
        demo.SUMMARY, demo.PLOT_JOINTS, demo.PLOT_WAKE, demo.PLOT_EXEC, demo.PLOT_LATENCY,
        demo.FRAME_LOG, demo.MCAP, demo.VIDEO,
    ):  # fmt: skip
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / demo.SUMMARY).read_text())
    assert summary["exit_codes"] == {"teleop-server": 0, "c5g-client": 0}
    assert "cpu_steal_pct_during_run" in summary["machine"]
    client = summary["client"]
    assert client["ticks"] > 0
    for key in ("wake_latency_us", "exec_time_us"):
        assert set(client[key]) == set(PERCENTILE_KEYS)
    assert summary["packet_accounting"]["client_received"] > 0
    assert summary["packet_accounting"]["received_equals_sum"] is True
    e2e = summary["end_to_end"]
    assert e2e["applied_packets"] > 0
    assert e2e["applied_packets"] + e2e["never_applied"] == e2e["sent_packets"]
    assert e2e["unknown_applied"] == 0
    for key in ("frame_to_applied_us", "frame_to_sent_us", "sent_to_applied_us"):
        assert set(e2e[key]) == set(PERCENTILE_KEYS)
    tracking = summary["tracking_error_deg"]
    for key in ("cmd_vs_target", "meas_vs_cmd"):
        assert len(tracking[key]["rms_deg"]) == 6
        assert len(tracking[key]["max_deg"]) == 6
    lag = summary["operator_lag"]
    assert lag is not None
    assert lag["lag_joints"] == [1, 2, 3]  # the synthetic operator moves all three
    assert len(lag["joint_lag_ms"]) == 6
    assert lag["rms_err_at_lag_deg"] <= lag["rms_err_deg"]
    assert "wrist" not in summary  # the arm error replaces the wrist error (SPEC 4)
    arm = summary["arm_error"]
    assert summary["mirror"] is False and arm["targets"]["mirror"] is False
    assert arm["targets"]["frames"] > 0 and arm["targets"]["band_deg"] == 10.0
    for key in ("reach_error_deg", "hand_error_deg"):
        assert set(arm["targets"][key]) == {"rows", "p50", "p95", "max", "rms"}
        assert set(arm["robot"][key]) == {"rows", "p50", "p95", "max", "rms"}
        # The robot follows the operator: its forearm and flange point the operator's way,
        # not against it (the inverted mapping was 100-150° off).
        assert arm["targets"][key]["p50"] < 20.0, (key, arm["targets"][key])
        assert arm["robot"][key]["p50"] < 45.0, (key, arm["robot"][key])
    assert arm["robot"]["reach_delay_ms"] is not None
    # The printed table names every block of the summary.
    for word in ("ticks", "deadline misses", "wake-up latency", "end-to-end", "tracking",
                 "operator -> robot", "arm error deg"):  # fmt: skip
        assert word in done.stdout
    # It ends by listing the files it wrote, the video first.
    listing = done.stdout.split("teleop-demo: wrote ", 1)[1].splitlines()[1:]
    assert Path(listing[0].strip()) == out / demo.VIDEO
    assert {Path(line.strip()).name for line in listing} == set(summary["files"])
    assert {p.name for p in out.iterdir()} == set(summary["files"])


@pytest.mark.slow
def test_an_ik_demo_rejects_nothing_and_gives_the_flanges_lag(tmp_path: Path) -> None:
    """ik mode on the synthetic operator, whose hand leaves the robot's reach: no packet is
    rejected, the poses out of reach are brought back (clamped), the flange's lag and the
    longest stretch without a new target are in the summary and the table."""
    out = tmp_path / "run"
    done = _run("--mode", "ik", "--duration", "4", "--out", str(out), "--no-video", "--no-plots")
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / demo.SUMMARY).read_text())
    packets = summary["client"]["packets"]
    assert packets["rejected"] == 0 and packets["applied"] > 0
    assert packets["clamped"] >= packets["ik_brought_back"] > 0
    flange = summary["flange"]
    assert flange["longest_stretch_without_new_target_s"] < 1.0
    assert len(flange["axis_lag_ms"]) == 3 and flange["rms_mm"] >= 0.0
    assert "operator -> flange" in done.stdout and "brought back" in done.stdout


@pytest.mark.slow
def test_no_video_skips_only_the_video(tmp_path: Path) -> None:
    out = tmp_path / "run"
    done = _run("--duration", "1", "--out", str(out), "--no-video", "--no-plots")
    assert done.returncode == 0, done.stderr
    assert not (out / demo.VIDEO).exists()
    assert (out / demo.MCAP).stat().st_size > 0
    assert demo.VIDEO not in json.loads((out / demo.SUMMARY).read_text())["files"]


@pytest.mark.slow
def test_a_demo_with_a_scene_runs_the_collision_monitor_and_plots_the_override(
    tmp_path: Path,
) -> None:
    from collision.scene import BUNDLED_SCENE

    out = tmp_path / "run"
    done = _run("--source", "synthetic", "--duration", "4", "--out", str(out),
                "--scene", str(BUNDLED_SCENE), "--no-realtime")  # fmt: skip
    assert done.returncode == 0, done.stderr
    for name in (demo.MONITOR_REPORT, demo.PLOT_OVERRIDE):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / demo.SUMMARY).read_text())
    collision = summary["collision"]
    assert collision["cycles"] > 0
    assert collision["end"] == "stream closed by the client"
    report = json.loads((out / demo.REPORT).read_text())
    assert report["state_stream"]["accepted"] == 1
    assert report["override"]["updates"] > 0


def test_a_bad_source_fails_with_the_server_stderr_and_leaves_no_folder(tmp_path: Path) -> None:
    broken = tmp_path / "broken.bvh"
    broken.write_text("not a BVH file\n")
    out = tmp_path / "run"
    done = _run("--source", str(broken), "--duration", "3", "--out", str(out))
    assert done.returncode == 1
    assert "teleop-server exited before listening" in done.stderr
    assert "broken.bvh" in done.stderr  # the server's own message, from its log tail
    assert not out.exists()  # no folder with only logs in it


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert demo.main(["--duration", "0"]) == 2
    assert demo.main(["--mode", "cartesian"]) == 2
    assert "teleop-demo: error" in capsys.readouterr().err


def _processes_naming(text: str) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if text in cmdline and "teleop-demo" not in cmdline:
                found.append(int(entry.name))
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc")
def test_sigterm_stops_both_processes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    demo_process = subprocess.Popen(
        [*DEMO, "--duration", "60", "--out", str(out), "--no-plots"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        # Both children are up once the server has logged the client's connection.
        while "connected" not in _read(out / demo.SERVER_STDERR):
            assert demo_process.poll() is None, demo_process.communicate()[1]
            assert time.monotonic() < deadline, "the pair did not start"
            time.sleep(0.1)
        assert len(_processes_naming(str(out))) == 2
        demo_process.terminate()
        _, stderr = demo_process.communicate(timeout=30)
        assert demo_process.returncode == 128 + signal.SIGTERM
        assert "stopped by SIGTERM" in stderr and "Traceback" not in stderr
        assert _processes_naming(str(out)) == []
    finally:
        if demo_process.poll() is None:
            demo_process.kill()
            demo_process.communicate()


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def _made_up_run(tmp_path: Path, *, t0_ns: int | None) -> tuple[Path, Path, Path]:
    from run_files.trajectory import CSV_HEADER

    report = {"period_s": 0.002, "ticks": 5, "packets": {"received": 3, "applied": 2,
              "superseded": 1, "stale": 0, "ignored": 0, "rejected": 0, "seq_gaps": 0}}  # fmt: skip
    if t0_ns is not None:
        report["t0_ns"] = t0_ns
    (tmp_path / "r.json").write_text(json.dumps(report))
    rows = []
    for k, seq in enumerate([0, 1, 1, 3, 3]):
        joints = ",".join(["0.1"] * 6 + ["0.1"] * 6 + ["0.1"] * 6)
        rows.append(f"{k * 0.002:.6f},{seq},{joints},5.000,100.000,100.000")
    (tmp_path / "t.csv").write_text(CSV_HEADER + "\n" + "\n".join(rows) + "\n")
    t0 = 10**12
    # Seq 1 entered at t0 + 1 ms, applied at tick 1 (t0 + 2 ms + 5 us); seq 2 superseded by 3.
    (tmp_path / "s.log").write_text(
        f"1 {t0 + 1_000_000} {t0 + 1_100_000}\n"
        f"2 {t0 + 4_000_000} {t0 + 4_100_000}\n"
        f"3 {t0 + 5_000_000} {t0 + 5_050_000}\n"
    )
    return tmp_path / "r.json", tmp_path / "t.csv", tmp_path / "s.log"


def test_analysis_uses_the_reported_t0(tmp_path: Path) -> None:
    from measurement.demo.run_summary import analyse

    analysis = analyse(*_made_up_run(tmp_path, t0_ns=10**12))
    assert analysis["t0_source"] == "report"
    joined = analysis["end_to_end"]
    assert joined.seq.tolist() == [1, 3]
    assert joined.latency_ns.tolist() == [1_005_000, 1_005_000]
    assert joined.never_applied == 1
    assert analysis["sent_in_run"] == 3


def test_analysis_without_t0_estimates_it_and_says_so(tmp_path: Path) -> None:
    from measurement.demo.run_summary import analyse

    analysis = analyse(*_made_up_run(tmp_path, t0_ns=None))
    assert analysis["t0_source"] == "estimated"
    assert analysis["end_to_end"].latency_ns.tolist() == [0, 0]  # low by the fastest: 1.005 ms


def test_steal_time_from_proc_stat(tmp_path: Path) -> None:
    from measurement.analysis.steal import cpu_times, steal_percent

    stat = tmp_path / "stat"
    stat.write_text("cpu  9 0 9 9 0 0 0 9 0 0\ncpu0 100 0 0 800 0 0 0 100 0 0\nintr 5\n")
    before = cpu_times(stat)
    assert list(before) == ["cpu0"]
    stat.write_text("cpu0 150 0 0 900 0 0 0 150 0 0\n")  # 200 jiffies later, 50 stolen
    assert steal_percent(before, cpu_times(stat)) == {"cpu0": 25.0}
    assert cpu_times(tmp_path / "missing") == {}


def test_steal_and_total_add_up_every_cpu(tmp_path: Path) -> None:
    from measurement.analysis.steal import cpu_times, steal_and_total

    stat = tmp_path / "stat"
    stat.write_text("cpu0 100 0 0 800 0 0 0 100 0 0\ncpu1 10 0 0 80 0 0 0 10 0 0\n\n")
    assert steal_and_total(cpu_times(stat)) == (110, 1100)
    assert steal_and_total({}) == (0, 0)


def test_ik_mode_moves_the_offsets_for_the_virtual_camera_and_the_recording_is_reachable(
    tmp_path: Path,
) -> None:
    """In ik mode the demo's server gets `--ik-offset-mm 3000 0 1000`; with it every frame of the
    bundled recording has an inverse-kinematics solution within the limits."""
    from c5g_client.profile import load_profile
    from comau_description.kinematics import inverse_nearest_values
    from teleop_server.comau.pipeline import TargetPipeline
    from teleop_server.comau.retarget import RetargetConfig
    from teleop_server.sources import DEFAULT_BVH_PATH, open_source

    args = demo.build_parser().parse_args(["--mode", "ik"])
    command = demo_pair._server_command(args, tmp_path)
    at = command.index("--ik-offset-mm")
    offset = tuple(float(v) for v in command[at + 1 : at + 4])
    assert offset == (3000.0, 0.0, 1000.0)
    assert "--ik-offset-mm" not in demo_pair._server_command(
        demo.build_parser().parse_args([]), tmp_path
    )
    profile = load_profile()
    pipeline = TargetPipeline(RetargetConfig(mode="ik", ik_offset_mm=offset))
    q = profile.home_rad.copy()
    frames = 0
    for frame in open_source(str(DEFAULT_BVH_PATH)).frames():
        result = pipeline.process(frame)
        assert result is not None
        solution = inverse_nearest_values(result[1], q, profile)
        assert solution is not None, f"frame {frames} unreachable: {result[1]}"
        q = solution
        frames += 1
    assert frames == 455


def test_operator_reference_holds_the_newest_frame_at_each_tick_clamped() -> None:
    """Packets 1..3 entered at 10, 20, 30 ns: a tick at 25 ns sees packet 2's frame, one before
    10 ns the first; a value beyond a limit is clamped; more packets than frames is an error."""
    from c5g_client.profile import load_profile
    from measurement.analysis.latency import SendRecords
    from measurement.demo.operator_reference import operator_at_ticks
    from measurement.errors import LogError

    profile = load_profile()
    send = SendRecords(
        seq=np.array([1, 2, 3]), frame_ns=np.array([10, 20, 30]), sent_ns=np.array([11, 21, 31])
    )
    joints = np.zeros((3, 6))
    joints[:, 0] = [0.1, 0.2, 10.0]
    ticks = np.array([5, 10, 25, 40])
    reference = operator_at_ticks(send, joints, ticks, profile)
    assert reference[:, 0].tolist() == pytest.approx([0.1, 0.1, 0.2, profile.position_max_rad[0]])
    with pytest.raises(LogError):
        operator_at_ticks(send, joints[:2], ticks, profile)


def test_operator_joints_loop_the_recording_as_the_server_does(tmp_path: Path) -> None:
    from measurement.demo.operator_reference import operator_joints
    from tests.test_server import write_recording

    recording = write_recording(tmp_path / "rec.jsonl", 4, invalid=(2,))
    rows = operator_joints(str(recording), 7)
    assert rows.shape == (7, 6)
    np.testing.assert_allclose(rows[3], rows[0])  # 3 valid frames, then the loop
    np.testing.assert_allclose(rows[6], rows[0])
