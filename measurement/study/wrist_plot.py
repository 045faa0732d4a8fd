"""The wrist's joints plot of `docs/wrist.md`: joints 4 and 5 of the thesis's wrist and of the
continuous one over one cycle of the synthetic operator, the robot's command following the
continuous one, the hand's bend from the robot's forearm against the singular band, and the hand
error (the flange's z against the operator's hand, SPEC 4's arm error).

Offline and deterministic, as `c5g-compare-interpolators` runs a stream: the server's pipeline
with its default filter (the One Euro filter), the client's Ruckig interpolator with velocity
feed-forward (the client's default) at 2 ms. The thesis's wrist is shown unfiltered (its raw
eqs. 4.10 and 4.12), the continuous wrist as it is sent (filtered) and as the robot is commanded.

    .venv/bin/python -m measurement.study.wrist_plot [OUT.png] [--source SPEC] [--duration S]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from c5g_client.profile import load_profile
from measurement.analysis.arm_error import hand_error_deg, wrist_bend_deg
from measurement.analysis.arm_stream import arm_stream
from measurement.plots.figures import save_figure
from measurement.study.rows import run_interpolator
from measurement.study.target_stream import build_target_stream, tick_targets
from teleop_server.filters.value_filter import FilterSettings

DEFAULT_OUT = Path("docs/images/wrist_joints.png")
PERIOD_S = 0.002
BAND_DEG = 10.0


def wrist_figure(spec: str, duration_s: float) -> Figure:
    profile = load_profile()
    thesis = arm_stream(spec, wrist="thesis", duration_s=duration_s)
    stream = build_target_stream(
        spec, duration_s=duration_s, filter=FilterSettings(kind="one-euro"), wrist="continuous"
    )
    ticks = tick_targets(stream, profile, PERIOD_S, extra_ticks=0)
    cmd = run_interpolator("ruckig", profile, PERIOD_S, ticks, feedforward="velocity")
    raw = arm_stream(spec, wrist="continuous", duration_s=duration_s)
    t_frames = thesis.t_s - thesis.t_s[0]
    t_ticks = np.arange(cmd.shape[0]) * PERIOD_S
    if stream.hand is None:
        raise ValueError(f"{spec}: the stream has no operator's hand")
    changes = np.flatnonzero(np.abs(np.diff(raw.values[:, 3])) > math.radians(45.0)) + 1

    figure = Figure(figsize=(13, 11))
    axes = figure.subplots(4, 1, sharex=True)
    for ax, joint, limit in ((axes[0], 3, 210.0), (axes[1], 4, 130.0)):
        ax.plot(t_frames, np.degrees(thesis.values[:, joint]), color="0.6", lw=1.0,
                label="thesis's eqs. 4.9-4.12 (unfiltered)")  # fmt: skip
        ax.plot(t_frames, np.degrees(stream.values[:, joint]), color="C0", lw=1.2,
                label="continuous wrist, sent (One Euro)")  # fmt: skip
        ax.plot(t_ticks, np.degrees(cmd[:, joint]), color="C1", lw=1.0, ls="--",
                label="robot command (Ruckig, feed-forward)")  # fmt: skip
        for sign in (-1.0, 1.0):
            ax.axhline(sign * limit, color="k", ls="-.", lw=0.8)
        ax.set_ylabel(f"joint {joint + 1} (deg)")
    for ax in axes[:2]:
        for k in changes:
            ax.axvline(t_frames[k], color="C3", lw=0.6, alpha=0.6)
    axes[0].set_title(
        "Joints 4 and 5 over one cycle of the synthetic operator (red: a branch change of the "
        "continuous wrist; dash-dot: the joint limits)"
    )
    axes[0].legend(loc="upper left", fontsize=8, ncol=3)
    bend = wrist_bend_deg(stream.values, stream.hand)
    axes[2].plot(t_frames, bend, color="C2", lw=1.0,
                 label="the hand's angle to the robot's forearm")  # fmt: skip
    axes[2].axhspan(0.0, BAND_DEG, color="C2", alpha=0.2, lw=0, label="singular band (10°)")
    axes[2].axhline(2 * BAND_DEG, color="C2", ls=":", lw=0.8, label="twice the band")
    axes[2].set_ylabel("bend (deg)")
    axes[2].legend(loc="upper left", fontsize=8, ncol=3)
    axes[3].plot(t_frames, hand_error_deg(thesis.values, thesis.hand), color="0.6", lw=0.9,
                 label="thesis")  # fmt: skip
    axes[3].plot(t_frames, hand_error_deg(stream.values, stream.hand), color="C0", lw=1.0,
                 label="continuous, sent")  # fmt: skip
    # The command against each new frame's hand as it arrives: between frames the operator's
    # hand is held while the command moves on, which would draw a sawtooth of the frame period.
    arrivals = np.flatnonzero(ticks.new)
    axes[3].plot(t_ticks[arrivals], hand_error_deg(cmd[arrivals], ticks.hand[arrivals]),
                 color="C1", lw=0.8, label="robot command (at each frame)")  # fmt: skip
    axes[3].set_yscale("symlog", linthresh=1.0)
    axes[3].set_ylabel("hand error (deg)")
    axes[3].set_xlabel("time (s)")
    axes[3].legend(loc="upper left", fontsize=8, ncol=3)
    for ax in axes:
        ax.grid(alpha=0.3)
    return figure


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m measurement.study.wrist_plot",
        description="Draw the wrist's joints plot of docs/wrist.md (offline, deterministic).",
    )
    parser.add_argument("out", nargs="?", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--source", default="synthetic")
    parser.add_argument("--duration", type=float, default=30.0, help="seconds (30: one cycle)")
    args = parser.parse_args(argv)
    save_figure(wrist_figure(args.source, args.duration), args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
