"""PNG plots of a run and of the interpolator study (matplotlib, no display needed).

Figures are built with `matplotlib.figure.Figure` and written by the Agg renderer: no pyplot, no
global figure state, nothing that needs a display. Inputs are numpy arrays (radians, µs).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from measurement.errors import InputError

__all__ = [
    "JointSeries",
    "plot_exec_parts",
    "plot_interpolators",
    "plot_joints",
    "plot_latency_histogram",
    "plot_override",
    "plot_wake_histogram",
    "plot_walk",
]

FloatArray = npt.NDArray[np.float64]
DPI = 110
MAX_HISTOGRAM_BINS = 2000
"""Bins of a latency histogram: 1 µs wide (cyclictest's ``-h`` buckets) until that many."""
JOINTS = 6


def _save(figure: Figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    return path


def plot_joints(
    path: Path,
    t_s: FloatArray,
    target: FloatArray,
    cmd: FloatArray,
    meas: FloatArray,
    *,
    names: Sequence[str] | None = None,
) -> Path:
    """Six subplots, one per joint: target, command and measured position (degrees) over time;
    `names` titles them (default "joint 1" .. "joint 6")."""
    figure = Figure(figsize=(12, 9))
    axes = figure.subplots(3, 2, sharex=True)
    for joint, ax in enumerate(axes.flat):
        ax.plot(t_s, np.degrees(target[:, joint]), lw=1.0, label="target", color="0.55")
        ax.plot(t_s, np.degrees(cmd[:, joint]), lw=1.0, label="command", color="C0")
        ax.plot(t_s, np.degrees(meas[:, joint]), lw=0.8, ls="--", label="measured", color="C3")
        ax.set_title(names[joint] if names is not None else f"joint {joint + 1}")
        ax.set_ylabel("deg")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time since the first tick (s)")
    axes.flat[0].legend(loc="best", fontsize="small")
    figure.suptitle("Joint targets, interpolated commands and measured positions")
    return _save(figure, path)


def _histogram(ax: object, values_us: FloatArray, label: str | None = None) -> float:
    """A step histogram with log counts; returns the bin width (µs)."""
    values = np.asarray(values_us, dtype=np.float64)
    if values.size == 0:
        return 1.0
    top = max(1.0, float(values.max()))
    width = max(1.0, math.ceil(top / MAX_HISTOGRAM_BINS))
    bins = np.arange(0.0, top + 2 * width, width)
    ax.hist(values, bins=bins, histtype="step", log=True, label=label)  # type: ignore[attr-defined]
    return width


def _tick_histogram(
    ax: Any, values_us: FloatArray, *, label: str, period_us: float, xlabel: str, title: str
) -> None:
    """A per-tick histogram (`_histogram`) with the period marked; ``title`` may name
    ``{width}``, the bin width in µs."""
    width = _histogram(ax, values_us, label)
    ax.axvline(period_us, color="C3", ls=":", label=f"period ({period_us:g} µs)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("ticks")
    ax.set_title(title.format(width=width))
    ax.legend()
    ax.grid(alpha=0.3)


def plot_wake_histogram(path: Path, wake_us: FloatArray, *, period_us: float) -> Path:
    """Wake-up latency histogram, log counts (like cyclictest ``-h``), with the period marked."""
    figure = Figure(figsize=(9, 5))
    _tick_histogram(
        figure.subplots(),
        wake_us,
        label="client ticks",
        period_us=period_us,
        xlabel="wake-up latency (µs, start of tick − release)",
        title=f"Wake-up latency, {len(wake_us)} ticks, bins of {{width:g}} µs",
    )
    return _save(figure, path)


def plot_exec_parts(
    path: Path,
    exec_us: FloatArray,
    parts_us: Mapping[str, Mapping[str, float]],
    *,
    period_us: float,
) -> Path:
    """Left: the execution time histogram (from the tick record). Right: p50, p99 and max of each
    timed part of the tick (from the report), log scale."""
    figure = Figure(figsize=(12, 5))
    left, right = figure.subplots(1, 2)
    _tick_histogram(
        left,
        exec_us,
        label="tick execution",
        period_us=period_us,
        xlabel="execution time (µs, start → end of the tick)",
        title="Execution time, bins of {width:g} µs",
    )
    names = list(parts_us)
    stats = ("p50", "p99", "max")
    x = np.arange(len(names))
    width = 0.8 / len(stats)
    for i, stat in enumerate(stats):
        heights = [max(float(parts_us[name].get(stat, 0.0)), 1e-3) for name in names]
        right.bar(x + (i - 1) * width, heights, width, label=stat)
    right.set_xticks(x, names)
    right.set_yscale("log")
    right.set_ylabel("µs")
    right.set_title("Execution time per part of the tick")
    right.legend()
    right.grid(alpha=0.3, axis="y")
    return _save(figure, path)


def plot_latency_histogram(path: Path, latency_us: FloatArray, *, note: str = "") -> Path:
    """End-to-end latency histogram (frame entered the server → target applied), log counts."""
    figure = Figure(figsize=(9, 5))
    ax = figure.subplots()
    width = _histogram(ax, latency_us, "packets")
    ax.set_xlabel("end-to-end latency (µs, frame entered the server → applied in a tick)")
    ax.set_ylabel("packets")
    ax.set_title(
        f"End-to-end latency, {len(latency_us)} packets, bins of {width:g} µs"
        + (f" ({note})" if note else "")
    )
    ax.grid(alpha=0.3)
    return _save(figure, path)


@dataclass(frozen=True, slots=True, kw_only=True)
class JointSeries:
    """One joint's target and the commands of several interpolators, on one time axis."""

    title: str
    t_s: FloatArray
    target: FloatArray
    commands: Mapping[str, FloatArray]

    def __post_init__(self) -> None:
        for name, cmd in self.commands.items():
            if cmd.shape != self.t_s.shape:
                raise InputError(f"{name}: command and time axis differ in length")
        if self.target.shape != self.t_s.shape:
            raise InputError("target and time axis differ in length")


def plot_interpolators(path: Path, series: Sequence[JointSeries], *, joint: int = 1) -> Path:
    """One subplot per source: the joint's target (steps) and each interpolator's command."""
    figure = Figure(figsize=(12, 4 * max(1, len(series))))
    axes = np.atleast_1d(figure.subplots(len(series), 1, squeeze=False).ravel())
    for ax, one in zip(axes, series, strict=True):
        ax.step(one.t_s, np.degrees(one.target), where="post", color="0.4", lw=1.2, label="target")
        for i, (name, cmd) in enumerate(one.commands.items()):
            ax.plot(one.t_s, np.degrees(cmd), lw=1.0, color=f"C{i}", label=name)
        ax.set_title(f"{one.title}: joint {joint}")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("deg")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    return _save(figure, path)


def plot_walk(
    path: Path,
    t_s: FloatArray,
    walk: Mapping[str, FloatArray],
) -> Path:
    """A walking robot's run: its walk commands over time (vx, vy, omega and the posture) and
    its base's path on the floor. `walk` holds the columns ``walk_vx``, ``walk_vy``,
    ``walk_omega``, ``posture``, ``base_x``, ``base_y``."""
    figure = Figure(figsize=(13, 5.5))
    command, floor = figure.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1.0]})
    command.step(t_s, walk["walk_vx"], where="post", label="vx (m/s)", color="C0")
    command.step(t_s, walk["walk_vy"], where="post", label="vy (m/s)", color="C1")
    command.step(t_s, walk["walk_omega"], where="post", label="omega (rad/s)", color="C2")
    command.step(t_s, 0.1 * walk["posture"], where="post", label="standing (x0.1)", color="0.5",
                 ls="--")  # fmt: skip
    command.set_xlabel("time since the first tick (s)")
    command.set_title("Walk commands in force")
    command.grid(alpha=0.3)
    command.legend(loc="best", fontsize="small")
    x, y = walk["base_x"], walk["base_y"]
    floor.plot(x, y, color="C0", lw=1.2)
    if x.size:
        floor.plot(x[:1], y[:1], "o", color="C2", label="start")
        floor.plot(x[-1:], y[-1:], "s", color="C3", label="end")
        floor.legend(loc="best", fontsize="small")
    floor.set_aspect("equal", adjustable="datalim")
    floor.locator_params(nbins=5)
    floor.set_xlabel("x (m)")
    floor.set_ylabel("y (m)")
    floor.set_title("The base's path on the floor")
    floor.grid(alpha=0.3)
    return _save(figure, path)


def plot_override(path: Path, t_s: FloatArray, override_pct: FloatArray, *, title: str) -> Path:
    """The speed override in force over the run (percent), from the CSV's ``override_pct``."""
    figure = Figure(figsize=(9, 3))
    ax = figure.add_subplot()
    ax.plot(t_s, override_pct, lw=1.0)
    ax.set_ylim(-5, 105)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("override (%)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    return _save(figure, path)
