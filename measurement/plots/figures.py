"""PNG plots of a run's motion and of the interpolator study (matplotlib, no display needed);
the timing plots are in `measurement.plots.timing`.

Figures are built with `matplotlib.figure.Figure` and written by the Agg renderer: no pyplot, no
global figure state, nothing that needs a display. Inputs are numpy arrays (radians, µs).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from measurement.errors import InputError

__all__ = [
    "JointSeries",
    "clamped_mask",
    "joints_figure",
    "plot_cartesian",
    "plot_interpolators",
    "plot_joints",
    "plot_override",
    "plot_walk",
    "save_figure",
]

FloatArray = npt.NDArray[np.float64]
DPI = 110
JOINTS = 6


def save_figure(figure: Figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    return path


MIN_SPAN_DEG = 2.0
"""A joint that moves less than this is shown on a span of this size, centred: a constant joint
is a flat line, not simulator noise blown up to fill the panel."""
LIMIT_MARGIN = 0.5
"""A limit is drawn when it is within this share of the shown span (plus MIN_SPAN_DEG) of the
data; a farther one (joint 6's ±2700°) is named in the title instead of squashing the plot."""
CLAMP_TOLERANCE_RAD = 1e-9


def _spans(mask: npt.NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, end) index ranges where `mask` is True."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def clamped_mask(
    target: FloatArray, low_rad: FloatArray, high_rad: FloatArray
) -> npt.NDArray[np.bool_]:
    """Ticks (rows) x joints where the applied target sits on a limit: the client clamped it."""
    tol = CLAMP_TOLERANCE_RAD
    return (target <= low_rad + tol) | (target >= high_rad - tol)


def plot_joints(
    path: Path,
    *series: FloatArray,
    low_rad: FloatArray | None = None,
    high_rad: FloatArray | None = None,
    names: Sequence[str] | None = None,
) -> Path:
    """`joints_figure(t_s, target, cmd, meas, ...)` written to `path`."""
    figure = joints_figure(*series, low_rad=low_rad, high_rad=high_rad, names=names)
    return save_figure(figure, path)


def joints_figure(
    t_s: FloatArray,
    target: FloatArray,
    cmd: FloatArray,
    meas: FloatArray,
    *,
    low_rad: FloatArray | None = None,
    high_rad: FloatArray | None = None,
    names: Sequence[str] | None = None,
) -> Figure:
    """Per joint: target (steps), command and measured position (degrees) with the limits as
    lines and the clamped spans shaded; beside it, the measured tracking error (measured −
    command), which is too small to see on the position scale. `names` titles the joints
    (default "joint 1" .. "joint 6")."""
    figure = Figure(figsize=(14, 13))
    grid = figure.add_gridspec(JOINTS, 2, width_ratios=(3, 1))
    t = np.asarray(t_s, dtype=np.float64)
    clamped = (
        clamped_mask(target, low_rad, high_rad)
        if low_rad is not None and high_rad is not None
        else np.zeros(target.shape, dtype=bool)
    )
    for joint in range(JOINTS):
        ax = figure.add_subplot(grid[joint, 0])
        err_ax = figure.add_subplot(grid[joint, 1], sharex=ax)
        values = np.degrees(np.concatenate((target[:, joint], cmd[:, joint], meas[:, joint])))
        lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 0.0)
        if hi - lo < MIN_SPAN_DEG:
            mid = (hi + lo) / 2
            lo, hi = mid - MIN_SPAN_DEG / 2, mid + MIN_SPAN_DEG / 2
        margin = LIMIT_MARGIN * (hi - lo) + MIN_SPAN_DEG
        view = [lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)]
        off_scale = []
        for name, limits in (("min", low_rad), ("max", high_rad)):
            if limits is None:
                continue
            limit = math.degrees(float(limits[joint]))
            if lo - margin <= limit <= hi + margin:
                ax.axhline(
                    limit, color="k", ls="-.", lw=0.9, label="limit" if name == "min" else None
                )
                view = [
                    min(view[0], limit - 0.02 * (hi - lo)),
                    max(view[1], limit + 0.02 * (hi - lo)),
                ]
            else:
                off_scale.append(f"{name} {limit:+g}°")
        for n, (a, b) in enumerate(_spans(clamped[:, joint])):
            label = "clamped" if n == 0 else None
            ax.axvspan(t[a], t[min(b, len(t) - 1)], color="C1", alpha=0.25, lw=0, label=label)
        ax.step(t, np.degrees(target[:, joint]), where="post", lw=1.0, label="target", color="0.55")
        ax.plot(t, np.degrees(cmd[:, joint]), lw=1.2, label="command", color="C0")
        ax.plot(t, np.degrees(meas[:, joint]), lw=0.9, ls="--", label="measured", color="C3")
        ax.set_ylim(*view)
        ax.ticklabel_format(axis="y", useOffset=False)
        name = names[joint] if names is not None else f"joint {joint + 1}"
        title = name
        if off_scale:
            title += f" (limits {', '.join(off_scale)} off the scale)"
        ax.set_title(title, fontsize="medium")
        ax.set_ylabel("deg")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small", ncol=5)
        err_ax.plot(t, np.degrees(meas[:, joint] - cmd[:, joint]), lw=0.8, color="C3")
        err_ax.set_title(f"{name}: measured − command", fontsize="medium")
        err_ax.set_ylabel("deg")
        err_ax.grid(alpha=0.3)
        if joint == JOINTS - 1:
            ax.set_xlabel("time since the first tick (s)")
            err_ax.set_xlabel("time (s)")
    figure.suptitle("Joint targets, interpolated commands and measured positions")
    return figure


def plot_cartesian(
    path: Path, t_s: FloatArray, target_m: FloatArray, reached_m: FloatArray
) -> Path:
    """ik mode: the flange position the target joints put it at vs the measured one (x, y, z in
    mm, base frame) and the distance between them."""
    figure = Figure(figsize=(12, 10))
    axes = figure.subplots(4, 1, sharex=True)
    for axis, ax in enumerate(axes[:3]):
        ax.plot(t_s, 1000 * target_m[:, axis], color="0.55", lw=1.2, label="target")
        ax.plot(t_s, 1000 * reached_m[:, axis], color="C3", lw=0.9, ls="--", label="reached")
        ax.set_ylabel(f"{'xyz'[axis]} (mm)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small")
    distance_mm = 1000 * np.linalg.norm(reached_m - target_m, axis=1)
    axes[3].plot(t_s, distance_mm, color="C0", lw=1.0)
    axes[3].set_ylabel("|reached − target| (mm)")
    axes[3].set_xlabel("time since the first tick (s)")
    axes[3].grid(alpha=0.3)
    figure.suptitle("Flange position: target (forward kinematics of the target joints) vs reached")
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)
