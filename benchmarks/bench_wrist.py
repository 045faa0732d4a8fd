"""Figures for the wrist (SPEC 4): jumps and the wrist error of the joints-mode targets, the
thesis's wrist against the continuous one, with no filter and with the server's default filter.

For each source (the synthetic operator, 60 s by default, and the bundled motion capture) and
each wrist: the wrist jumps per minute (a frame where joint 4 or 5 changes by more than 45° while
the bend is more than twice the singular band), the wrist error p50/p99/max outside the band (the
angle between the wrist of the values sent and the operator's hand in the forearm frame), and the
continuous wrist's branch changes forced by joint 4's limit. Deterministic: no clock, no
sockets; the same on any machine.

    .venv/bin/python benchmarks/bench_wrist.py [--quick] [--duration S] [--band DEG]
        [--noise-mm SIGMA]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from measurement.wrist import wrist_figures, wrist_stream
from teleop_server.sources import DEFAULT_BVH_PATH, SYNTHETIC_SPEC

WRISTS = ("thesis", "continuous")
FILTERS = ("none", "one-euro")


def _cell(value: float | None) -> str:
    return "   n/a" if value is None else f"{value:6.2f}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--duration", type=float, default=60.0, help="synthetic seconds (60)")
    parser.add_argument("--quick", action="store_true", help="20 s of the synthetic operator")
    parser.add_argument("--band", type=float, default=10.0, help="singular band, deg (10)")
    parser.add_argument("--noise-mm", type=float, default=0.0, help="synthetic noise (0)")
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
                    duration_s=duration, noise_mm=noise,
                )  # fmt: skip
                f = wrist_figures(stream, args.band)
                print(
                    f"| {stream.name} | {wrist} | {kind} | {f.jumps_per_min:5.1f} "
                    f"| {_cell(f.error_p50_deg)} | {_cell(f.error_p99_deg)} "
                    f"| {_cell(f.error_max_deg)} | {stream.forced} |"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
