"""Figures for the wrist (SPEC 4): jumps and the wrist error of the joints-mode targets, the
thesis's wrist against the continuous one, with no filter and with the server's default filter.

For each source (the synthetic operator, 60 s by default, and the bundled motion capture) and
each wrist: the wrist jumps per minute (a frame where joint 4 or 5 changes by more than 45° while
the bend is more than twice the singular band), the wrist error p50/p99/max outside the band (the
angle between the wrist of the values sent and the operator's hand in the forearm frame), and the
continuous wrist's branch changes forced by joint 4's limit. Deterministic: no clock, no
sockets; the same on any machine.

`--bound` adds how well any robot could follow the continuous wrist's joints 4 and 5 (unfiltered,
the first cycle of the synthetic operator and the bundled mocap): the least RMS error of a path
within the joint's acceleration limit, the whole target known in advance and no delay
(`measurement.wrist_bound`), for the Comau's joint 4 and for a joint 4 whose stroke never forces
a branch change (the same wrist with ±3600°), from 3 s on as the lag figures. A few seconds of
CPU per row.

    .venv/bin/python benchmarks/bench_wrist.py [--quick] [--duration S] [--band DEG]
        [--noise-mm SIGMA] [--seed N] [--bound]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import numpy as np

from c5g_client.profile import load_profile
from measurement.tracking import LAG_START_S
from measurement.wrist import WristStream, wrist_figures, wrist_stream
from measurement.wrist_bound import followable_rms_deg
from teleop_server.sources import DEFAULT_BVH_PATH, SYNTHETIC_SPEC
from teleop_server.wrist import ContinuousWrist, WristLimits, comau_wrist_limits

WRISTS = ("thesis", "continuous")
FILTERS = ("none", "one-euro")


def _cell(value: float | None) -> str:
    return "   n/a" if value is None else f"{value:6.2f}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument("--duration", type=float, default=60.0, help="synthetic seconds (60)")
    parser.add_argument("--quick", action="store_true", help="20 s of the synthetic operator")
    parser.add_argument("--band", type=float, default=10.0, help="singular band, deg (10)")
    parser.add_argument("--noise-mm", type=float, default=0.0, help="synthetic noise (0)")
    parser.add_argument("--seed", type=int, default=0, help="synthetic operator's seed (0)")
    parser.add_argument("--bound", action="store_true", help="the followable RMS of joints 4-5")
    args = parser.parse_args(argv)
    if args.quick:
        args.duration = 20.0
    sources = ((SYNTHETIC_SPEC, args.duration, args.noise_mm), (str(DEFAULT_BVH_PATH), None, 0.0))
    print(
        "| source | wrist | filter | jumps/min | err p50 (deg) | err p99 (deg) | err max (deg) "
        "| forced branch changes |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for spec, duration, noise in sources:
        for wrist in WRISTS:
            for kind in FILTERS:
                stream = wrist_stream(
                    spec, wrist=wrist, band_deg=args.band, filter_kind=kind,
                    duration_s=duration, noise_mm=noise, seed=args.seed,
                )  # fmt: skip
                f = wrist_figures(stream, args.band)
                print(
                    f"| {stream.name} | {wrist} | {kind} | {f.jumps_per_min:5.1f} "
                    f"| {_cell(f.error_p50_deg)} | {_cell(f.error_p99_deg)} "
                    f"| {_cell(f.error_max_deg)} | {stream.forced} |"
                )
    if args.bound:
        _bounds(args.band)
    return 0


UNFORCED_STROKE_DEG = 3600.0
"""A joint 4 that never reaches its limit: the continuous wrist with no branch change forced."""
BOUND_SYNTHETIC_S = 30.0
"""One cycle of the synthetic operator (the lower bound's dense solve grows with the square)."""


def _unforced(stream: WristStream, band_deg: float) -> np.ndarray:
    """Joints 4 and 5 of the continuous wrist on the stream's hand, joint 4's stroke ±3600°."""
    limits = comau_wrist_limits()
    wide = WristLimits(
        q4_min_rad=-math.radians(UNFORCED_STROKE_DEG),
        q4_max_rad=math.radians(UNFORCED_STROKE_DEG),
        q5_min_rad=limits.q5_min_rad,
        q5_max_rad=limits.q5_max_rad,
    )
    wrist = ContinuousWrist(singular_band_rad=math.radians(band_deg), limits=wide)
    rows = []
    for u in stream.u:
        if not np.all(np.isfinite(u)):
            rows.append(wrist.value)
            continue
        rows.append(wrist.step((float(u[0]), float(u[1]), float(u[2]))))
    return np.degrees(np.asarray(rows))


def _bounds(band_deg: float) -> None:
    profile = load_profile()
    accel = np.degrees(profile.max_acceleration_rad_s2)
    print()
    print("| source | joint 4 as sent: forced / least RMS (deg) | joint 4, no forced change "
          "(deg) | joint 5 (deg) |")  # fmt: skip
    print("|---|---|---|---|")
    for spec, duration in ((SYNTHETIC_SPEC, BOUND_SYNTHETIC_S), (str(DEFAULT_BVH_PATH), None)):
        stream = wrist_stream(spec, band_deg=band_deg, duration_s=duration)
        q = np.degrees(stream.values)
        wide = _unforced(stream, band_deg)
        j4 = followable_rms_deg(q[:, 3], stream.t_s, float(accel[3]), LAG_START_S)
        j4_wide = followable_rms_deg(wide[:, 0], stream.t_s, float(accel[3]), LAG_START_S)
        j5 = followable_rms_deg(q[:, 4], stream.t_s, float(accel[4]), LAG_START_S)
        print(f"| {stream.name} | {stream.forced} / {j4:.1f} | {j4_wide:.1f} | {j5:.1f} |")


if __name__ == "__main__":
    raise SystemExit(main())
