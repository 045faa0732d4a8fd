"""The plots are written as PNG files without a display."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from measurement.errors import InputError
from measurement.plots import figures as plots
from measurement.plots import timing as timing_plots

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == PNG_MAGIC


def test_run_plots(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    n = 500
    t_s = np.arange(n) * 0.002
    target = np.tile(np.sin(t_s)[:, None], (1, 6))
    wake_us = rng.exponential(20.0, n)
    written = [
        plots.plot_joints(tmp_path / "j.png", t_s, target, target * 0.9, target * 0.89),
        timing_plots.plot_wake_histogram(tmp_path / "w.png", wake_us, period_us=2000.0),
        timing_plots.plot_exec_parts(
            tmp_path / "e.png",
            rng.exponential(150.0, n),
            {"decode": {"p50": 10.0, "p99": 50.0, "max": 90.0}, "sim": {"p50": 100.0}},
            period_us=2000.0,
        ),
        timing_plots.plot_latency_histogram(tmp_path / "l.png", rng.exponential(900.0, 60)),
    ]
    assert all(_is_png(p) for p in written)


def test_histograms_of_no_samples_still_write_a_file(tmp_path: Path) -> None:
    path = timing_plots.plot_latency_histogram(tmp_path / "empty.png", np.zeros(0))
    assert _is_png(path)


def test_interpolator_plot_checks_lengths(tmp_path: Path) -> None:
    t_s = np.arange(10) * 0.002
    series = plots.JointSeries(
        title="x", t_s=t_s, target=np.zeros(10), commands={"ruckig": np.ones(10)}
    )
    assert _is_png(plots.plot_interpolators(tmp_path / "i.png", [series, series]))
    with pytest.raises(InputError, match="pid"):
        plots.JointSeries(title="x", t_s=t_s, target=np.zeros(10), commands={"pid": np.ones(9)})


def _joint_run() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint 1 sweeps into its +170° limit and is clamped there; joint 6 stays at 0 with
    simulator-sized noise on the measurement."""
    rng = np.random.default_rng(1)
    n = 1000
    t_s = np.arange(n) * 0.002
    low = np.radians([-170.0, -85.0, -170.0, -210.0, -130.0, -2700.0])
    high = np.radians([170.0, 155.0, 0.0, 210.0, 130.0, 2700.0])
    target = np.zeros((n, 6))
    target[:, 0] = np.minimum(np.radians(120.0 + 100.0 * t_s), high[0])
    target[:, 2] = -1.0
    meas = target + rng.normal(0.0, 1e-7, target.shape)
    return t_s, target, meas, low, high


def test_joints_plot_shades_clamped_spans_draws_near_limits_and_keeps_noise_flat() -> None:
    t_s, target, meas, low, high = _joint_run()
    figure = plots.joints_figure(t_s, target, target, meas, low_rad=low, high_rad=high)
    position_axes = figure.axes[0::2]
    error_axes = figure.axes[1::2]
    joint1, joint6 = position_axes[0], position_axes[5]
    # Joint 1: its +170° limit is near its data and drawn; the clamped span is shaded.
    assert any(np.allclose(line.get_ydata(), 170.0) for line in joint1.get_lines())
    spans = [p for p in joint1.patches]
    assert len(spans) == 1
    first_clamped = t_s[np.flatnonzero(target[:, 0] >= high[0])[0]]
    assert spans[0].get_x() == pytest.approx(first_clamped)
    # Joint 6: constant, shown on MIN_SPAN_DEG, its ±2700° limits named, not drawn.
    bottom, top = joint6.get_ylim()
    assert top - bottom >= plots.MIN_SPAN_DEG
    assert "2700" in joint6.get_title()
    assert not joint6.patches
    # The tracking error has panels of its own (measured − command).
    assert all("measured − command" in ax.get_title() for ax in error_axes)


def test_deadline_misses_are_ticks_ending_after_the_next_release(tmp_path: Path) -> None:
    wake = np.array([5.0, 1900.0, 10.0, 2500.0])
    execute = np.array([100.0, 150.0, 100.0, 10.0])
    assert timing_plots.deadline_misses(wake, execute, 2000.0).tolist() == [
        False,
        True,
        False,
        True,
    ]
    t_s = np.arange(4) * 0.002
    path = timing_plots.plot_wake_histogram(tmp_path / "w.png", wake, period_us=2000.0, t_s=t_s,
                                     exec_us=execute)  # fmt: skip
    assert _is_png(path)


def test_latency_plot_with_phases_and_the_cartesian_plot_write_files(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    phase = rng.uniform(0.0, 2000.0, 200)
    latency = (150.0 - phase) % 2000.0 + 100.0
    path = timing_plots.plot_latency_histogram(tmp_path / "l.png", latency, phase_us=phase,
                                        period_us=2000.0)  # fmt: skip
    assert _is_png(path)
    t_s = np.arange(50) * 0.002
    target = np.column_stack([np.sin(t_s), np.cos(t_s), t_s])
    assert _is_png(plots.plot_cartesian(tmp_path / "c.png", t_s, target, target + 0.001))
