"""The tick's interpolator part with and without velocity feed-forward.

Replays the synthetic operator's target stream (10 mm of sensor noise, the server's default
filter) tick by tick at 2 ms, as the client's loop does (a new target at its arrival tick, then
one step), through a plain `RuckigInterpolator` and through `VelocityFeedForward` around one, in
interleaved blocks of 500 ticks so that both see the same machine. Prints per-tick time
(set_target when a packet came + step, µs: p50/p90/p99/max) of each, of the ticks that took a new
target, and the ratios. Figures, not assertions: the machine is shared and noisy.

    .venv/bin/python benchmarks/bench_feedforward.py [--quick]
"""

from __future__ import annotations

import argparse
import gc
import time
from collections.abc import Sequence

import numpy as np

from c5g_client.feedforward import VelocityFeedForward
from c5g_client.interpolators import Interpolator, RuckigInterpolator
from c5g_client.profile import load_profile
from measurement.study.target_stream import build_target_stream, tick_targets
from teleop_server.filters.value_filter import FilterSettings

PERIOD_S = 0.002
BLOCK_TICKS = 500
FULL_S = 30.0
QUICK_S = 6.0


def _block(interp: Interpolator, target: np.ndarray, new: np.ndarray, out: np.ndarray) -> None:
    clock = time.perf_counter_ns
    for k in range(target.shape[0]):
        start = clock()
        if new[k]:
            interp.set_target(target[k])
        interp.step()
        out[k] = clock() - start


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_S:g} s, not {FULL_S:g} s")
    args = parser.parse_args(argv)
    profile = load_profile()
    stream = build_target_stream(
        "synthetic",
        duration_s=QUICK_S if args.quick else FULL_S,
        filter=FilterSettings(kind="one-euro"),
        noise_mm=10.0,
    )
    ticks = tick_targets(stream, profile, PERIOD_S, extra_ticks=0)
    plain = RuckigInterpolator(profile, PERIOD_S)
    forward = VelocityFeedForward(RuckigInterpolator(profile, PERIOD_S), profile, PERIOD_S)
    rows: dict[str, Interpolator] = {"ruckig": plain, "ruckig + feed-forward": forward}
    times = {name: np.zeros(ticks.target.shape[0], dtype=np.int64) for name in rows}
    for interp in rows.values():
        interp.reset(ticks.target[0].copy())
    gc.collect()
    gc.disable()
    try:
        for start in range(0, ticks.target.shape[0], BLOCK_TICKS):
            rows_slice = slice(start, start + BLOCK_TICKS)
            for name, interp in rows.items():
                _block(interp, ticks.target[rows_slice], ticks.new[rows_slice],
                       times[name][rows_slice])  # fmt: skip
    finally:
        gc.enable()
    print(f"{ticks.target.shape[0]} ticks, {int(np.count_nonzero(ticks.new))} new targets; "
          "µs per tick (set_target when new + step)")  # fmt: skip
    print("| row | ticks | p50 | p90 | p99 | max | new-target p50 | new-target p99 |")
    print("|---|---|---|---|---|---|---|---|")
    figures = {}
    for name, ns in times.items():
        us = ns / 1000.0
        new_us = us[ticks.new]
        p = np.percentile(us, [50, 90, 99])
        q = np.percentile(new_us, [50, 99])
        figures[name] = (p[0], q[0])
        print(f"| {name} | {us.shape[0]} | {p[0]:.1f} | {p[1]:.1f} | {p[2]:.1f} | "
              f"{us.max():.1f} | {q[0]:.1f} | {q[1]:.1f} |")  # fmt: skip
    (base, base_new), (ff, ff_new) = figures.values()
    print(
        f"ratio feed-forward / plain: p50 {ff / base:.2f}, new-target p50 {ff_new / base_new:.2f}"
    )
    print(f"feed-forward: {forward.estimates} targets given a velocity, {forward.restarts} "
          f"restarts, {forward.stall_stops} stall stops")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
