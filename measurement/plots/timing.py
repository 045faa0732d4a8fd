"""PNG plots of a run's timing: wake-up latency (histogram, and over time with the deadline
misses marked), execution time per part of the tick, end-to-end latency (matplotlib, Agg, no
display needed). Inputs are numpy arrays in µs."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from measurement.plots.figures import FloatArray, save_figure

__all__ = [
    "deadline_misses",
    "plot_exec_parts",
    "plot_latency_histogram",
    "plot_wake_histogram",
]

MAX_HISTOGRAM_BINS = 2000
"""Bins of a latency histogram: 1 µs wide (cyclictest's ``-h`` buckets) until that many."""


def _label(ax: object, x: str, y: str, title: str) -> None:
    """Axis labels, title, a small legend top right and a light grid."""
    ax.set_xlabel(x)  # type: ignore[attr-defined]
    ax.set_ylabel(y)  # type: ignore[attr-defined]
    ax.set_title(title)  # type: ignore[attr-defined]
    ax.legend(loc="upper right", fontsize="small")  # type: ignore[attr-defined]
    ax.grid(alpha=0.3)  # type: ignore[attr-defined]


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


def deadline_misses(
    wake_us: FloatArray, exec_us: FloatArray, period_us: float
) -> npt.NDArray[np.bool_]:
    """Ticks that ended after their next release (SPEC 6): wake-up latency + execution > period."""
    return np.asarray(wake_us) + np.asarray(exec_us) > period_us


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


def plot_wake_histogram(
    path: Path,
    wake_us: FloatArray,
    *,
    period_us: float,
    t_s: FloatArray | None = None,
    exec_us: FloatArray | None = None,
) -> Path:
    """Wake-up latency histogram, log counts (like cyclictest ``-h``), with the period marked;
    given the ticks' times and execution times, beside it the latency over time with the
    deadline misses marked, so that one sees when the outliers came."""
    figure = Figure(figsize=(15 if t_s is not None and exec_us is not None else 9, 5))
    if t_s is not None and exec_us is not None:
        over_time, ax = figure.subplots(1, 2, width_ratios=(3, 2))
        missed = deadline_misses(wake_us, exec_us, period_us)
        over_time.plot(t_s, np.maximum(wake_us, 0.1), ".", ms=1.5, color="C0", label="tick")
        over_time.plot(
            t_s[missed],
            np.maximum(wake_us[missed], 0.1),
            "x",
            ms=7,
            color="C3",
            label=f"deadline miss ({int(missed.sum())})",
        )
        for t in t_s[missed]:
            over_time.axvline(t, color="C3", lw=0.5, alpha=0.4)
        over_time.axhline(period_us, color="C3", ls=":", label=f"period ({period_us:g} µs)")
        over_time.set_yscale("log")
        _label(
            over_time,
            "time since the first tick (s)",
            "wake-up latency (µs)",
            "Wake-up latency over time (a miss: wake-up + execution > period)",
        )
    else:
        ax = figure.subplots()
    _tick_histogram(
        ax,
        wake_us,
        label="client ticks",
        period_us=period_us,
        xlabel="wake-up latency (µs, start of tick − release)",
        title=f"Wake-up latency, {len(wake_us)} ticks, bins of {{width:g}} µs",
    )
    return save_figure(figure, path)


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
    return save_figure(figure, path)


def plot_latency_histogram(
    path: Path,
    latency_us: FloatArray,
    *,
    note: str = "",
    phase_us: FloatArray | None = None,
    period_us: float | None = None,
) -> Path:
    """End-to-end latency histogram (frame entered the server → target applied), log counts;
    given each packet's phase (when it was sent, within the client's period), beside it the
    latency against that phase: a packet sent just after a tick started waits almost a whole
    period for the next one, so the latency falls with slope −1 across the period (a sawtooth),
    and the histogram's clusters are the phases the frames fell at (the frame rate against the
    client's tick rate)."""
    figure = Figure(figsize=(15 if phase_us is not None and period_us is not None else 9, 5))
    if phase_us is not None and period_us is not None:
        ax, phase_ax = figure.subplots(1, 2)
        phase_ax.plot(phase_us, latency_us, ".", ms=3, color="C0", label="packet")
        if len(latency_us):
            # A tick starts at about phase c (release + wake-up); a packet sent at phase x is
            # applied by the next tick start: latency ≈ (c − x) mod period, a sawtooth.
            c = float(np.median((latency_us + phase_us) % period_us))
            x = np.linspace(0.0, period_us, 801)
            y = (c - x) % period_us
            y[1:][np.diff(y) > 0] = np.nan  # no vertical line at the wrap
            phase_ax.plot(
                x,
                y,
                color="C3",
                lw=1,
                ls=":",
                label=f"(c − phase) mod period, c = {c:.0f} µs: wait for a tick start",
            )
        phase_ax.set_xlim(0, period_us)
        _label(
            phase_ax,
            "phase of the send in the client's period (µs after a release)",
            "end-to-end latency (µs)",
            "Latency against the frame's phase in the client's tick",
        )
    else:
        ax = figure.subplots()
    width = _histogram(ax, latency_us, "packets")
    ax.set_xlabel("end-to-end latency (µs, frame entered the server → applied in a tick)")
    ax.set_ylabel("packets")
    ax.set_title(
        f"End-to-end latency, {len(latency_us)} packets, bins of {width:g} µs"
        + (f" ({note})" if note else "")
    )
    ax.grid(alpha=0.3)
    return save_figure(figure, path)
