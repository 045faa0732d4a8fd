"""The bridge benchmark runs and prints its three parts (never checked: timing is not a test)."""

from __future__ import annotations

import pytest

from tests.test_protocol_bench import BENCH_DIR, load


@pytest.mark.slow
def test_the_bridge_benchmark_prints_latency_step_cost_and_fan_out(
    capsys: pytest.CaptureFixture[str],
) -> None:
    bench = load(BENCH_DIR / "bench_bridge.py")
    argv = ["--seconds", "1.5", "--rounds", "1", "--block-s", "0.5", "--no-realtime"]
    assert bench.main(argv) == 0
    out = capsys.readouterr().out
    assert "zenoh /joint_states" in out and "Foxglove /joint_states" in out
    for variant in ("off", "1 observer", "bridge"):
        assert f"\n{variant} " in out
    assert out.count("load average") >= 4
    fan_out = out.split("## 3.")[1].splitlines()
    assert len([line for line in fan_out if line[:1].isdigit()]) == 8
