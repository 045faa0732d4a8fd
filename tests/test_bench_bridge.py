"""The bridge benchmark runs and prints its four parts (never checked: timing is not a test)."""

from __future__ import annotations

import pytest

from tests.test_protocol_bench import BENCH_DIR, load


@pytest.mark.slow
def test_the_bridge_benchmark_prints_latency_step_cost_fan_out_and_trajectories(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Every transport in one run: zenoh, rclpy (the ros2 extra is installed) and Foxglove for
    the state, then rclpy alone; rclpy and zenoh for the trajectories."""
    bench = load(BENCH_DIR / "bench_bridge.py")
    argv = ["--seconds", "1.5", "--rounds", "1", "--block-s", "0.5", "--no-realtime",
            "--trajectories", "1", "--rclpy-alone"]  # fmt: skip
    assert bench.main(argv) == 0
    out = capsys.readouterr().out
    latency, alone = out.split("## 1.")[1].split("## 2.")[0].split("## 1b.")
    for name in ("zenoh", "rclpy", "Foxglove"):
        row = next(line for line in latency.splitlines() if line.startswith(f"{name} /joint"))
        assert "no messages" not in row
    assert "rclpy /joint_states" in alone and "no messages" not in alone
    for variant in ("off", "1 observer", "bridge"):
        assert f"\n{variant} " in out
    assert out.count("load average") >= 6
    fan_out = out.split("## 3.")[1].split("## 4.")[0].splitlines()
    assert len([line for line in fan_out if line[:1].isdigit()]) == 8
    trajectories = out.split("## 4.")[1]
    for transport in ("rclpy", "zenoh"):
        row = next(line for line in trajectories.splitlines() if line.startswith(transport))
        assert row.split()[2] == "10/10"  # every point's packet
