"""Figures for how the robot follows the operator (SPEC 4's arm error), on the synthetic operator
(10 mm of sensor noise, the defaults) and the bundled motion capture.

- **Values sent** (offline, deterministic): each source through the server's pipeline, with no
  filter and with the server's default (One Euro), same heading and mirrored: the reach error
  and the hand error p50 / p95 / max, the wrist jumps a minute (joint 4 or 5 by > 45° in a frame
  with the hand > 20° from the robot's forearm), the values outside the joint limits, and the
  continuous wrist's branch changes forced by joint 4's limit.
- **Bound** (offline): the arm error of the nearest path within the joints' speed and
  acceleration limits (`measurement.analysis.arm_bound`) on the same operator, RMS from 3 s on.
- **Live** (two real processes, `teleop-demo` with its defaults): the delay that best aligns
  the measured robot with the operator, its reach and hand RMS there, and the ratio to the
  bound.
- **Glass to robot** (a camera source): a video of a photo's person stepping towards the camera
  and back (the photo scaled over time, 30 frames/s; this moves joint 2), played by
  `teleop-demo` as a camera would deliver it: capture -> the frame entering the pipeline (pose
  estimate included), p50 / p95, plus the robot's delay behind those frames (the live delay
  above, measured on joint 2's motion), summed.

The live figures depend on the machine (shared, 2 cores here): each is printed with the
1-minute load average when it was taken.

    .venv/bin/python benchmarks/bench_follow.py [--quick] [--no-live] [--no-camera]
        [--no-bound] [--live-s S]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from measurement.analysis.arm_bound import arm_bound  # noqa: E402
from measurement.analysis.arm_stream import arm_stream, stream_figures  # noqa: E402
from measurement.analysis.tracking import LAG_START_S  # noqa: E402
from teleop_server.sources import DEFAULT_BVH_PATH, SYNTHETIC_SPEC  # noqa: E402

NOISE_MM = 10.0
SYNTHETIC_S = 60.0
BOUND_SYNTHETIC_S = 30.0
"""One cycle of the synthetic operator (the bound's dense solve grows with the square)."""
FPS = 30.0
STEP_PERIOD_S = 4.0
"""The photo's person steps towards the camera and back once in this time."""


def _load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def _f(value: float | None, spec: str = "6.2f") -> str:
    return "   n/a" if value is None else format(value, spec)


def _sources(quick: bool) -> list[tuple[str, str, float | None, float]]:
    synthetic_s = 20.0 if quick else SYNTHETIC_S
    return [
        ("synthetic", SYNTHETIC_SPEC, synthetic_s, NOISE_MM),
        ("mocap", str(DEFAULT_BVH_PATH), None, 0.0),
    ]


def values_sent(quick: bool) -> None:
    print("## Values sent (offline)\n")
    print(
        "| source | filter | mirror | reach p50/p95/max (deg) | hand p50/p95/max (deg) "
        "| jumps/min | outside limits | forced branch changes |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, spec, duration, noise in _sources(quick):
        for kind in ("none", "one-euro"):
            for mirror in (False, True):
                stream = arm_stream(
                    spec, filter_kind=kind, duration_s=duration, noise_mm=noise, mirror=mirror
                )
                f = stream_figures(stream)
                r, h = f.reach, f.hand
                reach = "n/a" if r is None else f"{r.p50_deg:.2f}/{r.p95_deg:.2f}/{r.max_deg:.2f}"
                hand = "n/a" if h is None else f"{h.p50_deg:.2f}/{h.p95_deg:.2f}/{h.max_deg:.2f}"
                share = 100.0 * f.out_of_limits / f.frames
                print(
                    f"| {label} | {kind} | {'yes' if mirror else 'no'} | {reach} | {hand} "
                    f"| {f.jumps_per_min:.1f} ({f.jumps}) | {f.out_of_limits} of {f.frames} "
                    f"({share:.2f} %) | {stream.forced} |"
                )
    print()


def bounds(quick: bool) -> dict[str, tuple[float, float]]:
    print("## Bound: the nearest path within the speed and acceleration limits (offline)\n")
    print("| source | reach RMS (deg) | hand RMS (deg) | reach p95 | hand p95 |")
    print("|---|---|---|---|---|")
    found = {}
    for label, spec, duration, noise in _sources(quick):
        if duration is not None:
            duration = min(duration, BOUND_SYNTHETIC_S)
        stream = arm_stream(spec, duration_s=duration, noise_mm=noise)
        b = arm_bound(stream.values, stream.t_s, stream.reach, stream.hand, start_s=LAG_START_S)
        if b.reach is None or b.hand is None:
            continue
        found[label] = (b.reach.rms_deg, b.hand.rms_deg)
        print(
            f"| {label} | {b.reach.rms_deg:.2f} | {b.hand.rms_deg:.2f} | {b.reach.p95_deg:.2f} "
            f"| {b.hand.p95_deg:.2f} |"
        )
    print()
    return found


def _demo(args: list[str], folder: Path) -> dict[str, Any]:
    """One `teleop-demo` run into `folder`; its summary.json."""
    command = [sys.executable, "-m", "measurement.demo", *args, "--no-video", "--no-plots",
               "--no-progress", "--out", str(folder)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO_ROOT, check=False)
    if done.returncode != 0:
        raise SystemExit(f"teleop-demo {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    summary: dict[str, Any] = json.loads((folder / "summary.json").read_text())
    return summary


def _robot(summary: dict[str, Any]) -> tuple[str, float | None, float | None]:
    """("reach/hand delay ms", reach RMS, hand RMS) of a demo's measured robot."""
    robot = ((summary.get("arm_error") or {}).get("robot")) or {}
    reach = (robot.get("reach_error_deg") or {}).get("rms")
    hand = (robot.get("hand_error_deg") or {}).get("rms")
    delays = f"{_f(robot.get('reach_delay_ms'), '.0f')}/{_f(robot.get('hand_delay_ms'), '.0f')}"
    return delays, reach, hand


def live(quick: bool, live_s: float, bound: dict[str, tuple[float, float]]) -> None:
    print("## Live: teleop-demo with its defaults (two processes)\n")
    print(
        "| source | run (s) | delay reach/hand (ms) | reach RMS (deg) | hand RMS (deg) "
        "| reach / bound | hand / bound | targets reach/hand p95 (deg) | load |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    runs = [
        ("synthetic", ["--source", "synthetic", "--noise-mm", str(NOISE_MM)], live_s),
        ("mocap", ["--source", "bundled-mocap"], min(live_s, 18.0)),
    ]
    with tempfile.TemporaryDirectory() as folder:
        for label, extra, seconds in runs:
            out = Path(folder) / label
            summary = _demo([*extra, "--duration", f"{seconds:g}"], out)
            delay, reach, hand = _robot(summary)
            targets = (summary.get("arm_error") or {}).get("targets") or {}
            t_reach = (targets.get("reach_error_deg") or {}).get("p95")
            t_hand = (targets.get("hand_error_deg") or {}).get("p95")
            b_reach, b_hand = bound.get(label, (math.nan, math.nan))
            ratio_reach = None if reach is None else reach / b_reach
            ratio_hand = None if hand is None else hand / b_hand
            print(
                f"| {label} | {seconds:g} | {delay} | {_f(reach)} | {_f(hand)} "
                f"| {_f(ratio_reach)} | {_f(ratio_hand)} | {_f(t_reach)}/{_f(t_hand)} "
                f"| {_load()} |"
            )
    print()


def _stepping_video(path: Path, seconds: float) -> Path:
    """The photo's person stepping towards the camera and back: the photo scaled between 0.6
    and 0.9 of its size about the canvas centre, one step every `STEP_PERIOD_S`."""
    from tests import camera_media as media

    picture = media.photo()
    images = []
    for i in range(round(seconds * FPS)):
        phase = 2 * math.pi * i / (STEP_PERIOD_S * FPS)
        scale = 0.75 - 0.15 * math.cos(phase)
        placement = media.Placement(
            left_px=320.0 - 256 * scale, top_px=240.0 - 256 * scale, scale=scale
        )
        images.append(media.frame(placement, picture))
    return media.write_video(path, images, FPS)


def glass_to_robot(live_s: float) -> None:
    print("## Glass to robot: a video of a person stepping towards the camera, 30 frames/s\n")
    from measurement.analysis.latency import read_send_log
    from run_files.frame_log import read_frame_log
    from run_files.names import FRAME_LOG, SEND_LOG

    with tempfile.TemporaryDirectory() as folder:
        video = _stepping_video(Path(folder) / "stepping.avi", max(live_s, 12.0))
        out = Path(folder) / "run"
        summary = _demo(["--source", str(video), "--duration", f"{live_s:g}"], out)
        frames = {r["seq"]: r for r in read_frame_log(out / FRAME_LOG)}
        send = read_send_log(out / SEND_LOG)
        entry_ms = np.array(
            [
                (int(f_ns) - frames[int(seq)]["capture_ns"]) / 1e6
                for seq, f_ns in zip(send.seq, send.frame_ns, strict=True)
                if int(seq) in frames
            ]
        )
        delays, reach, hand = _robot(summary)
        lag = summary.get("operator_lag") or {}
        joint_lag = (lag.get("joint_lag_ms") or [None, None])[1]
        p50, p95 = (float(np.percentile(entry_ms, q)) for q in (50, 95))
        print("| figure | value |")
        print("|---|---|")
        print(f"| frames | {entry_ms.size} |")
        print(f"| capture -> frame in the pipeline (ms) p50 / p95 | {p50:.0f} / {p95:.0f} |")
        print(f"| measured joint 2 behind the frames (ms) | {_f(joint_lag, '.0f')} |")
        if joint_lag is not None:
            print(
                f"| **glass to robot**, joint 2 (ms) p50 / p95 | {p50 + joint_lag:.0f} / "
                f"{p95 + joint_lag:.0f} |"
            )
        print(f"| arm: delay reach/hand (ms); RMS reach / hand (deg) | {delays}; {_f(reach)} / "
              f"{_f(hand)} |")  # fmt: skip
        print(f"| load | {_load()} |")
    print()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument("--quick", action="store_true", help="20 s of the synthetic operator")
    parser.add_argument("--no-live", dest="live", action="store_false", help="offline only")
    parser.add_argument("--no-camera", dest="camera", action="store_false",
                        help="skip glass to robot")  # fmt: skip
    parser.add_argument("--no-bound", dest="bound", action="store_false", help="skip the bound")
    parser.add_argument("--live-s", type=float, default=33.0, help="live run seconds (33)")
    args = parser.parse_args(argv)
    values_sent(args.quick)
    found = bounds(args.quick) if args.bound else {}
    if args.live:
        live(args.quick, args.live_s, found)
    if args.camera:
        glass_to_robot(min(args.live_s, 20.0))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
