"""The state stream benchmark runs and prints its figures (never checked: timing is not a test)."""

from __future__ import annotations

import pytest

from tests.test_protocol_bench import BENCH_DIR, load


@pytest.mark.slow
def test_the_state_stream_benchmark_prints_every_variant(
    capsys: pytest.CaptureFixture[str],
) -> None:
    bench = load(BENCH_DIR / "bench_state_stream.py")
    assert bench.main(["--rounds", "1", "--block-s", "0.5", "--no-realtime"]) == 0
    out = capsys.readouterr().out
    for variant in ("off", "0 observers", "1 observer", "4 observers"):
        assert f"\n{variant} " in out
    assert "one observer at 100 Hz" in out
