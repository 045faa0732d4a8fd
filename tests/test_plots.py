"""The plots are written as PNG files without a display."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from measurement import plots
from measurement.errors import InputError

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
        plots.plot_wake_histogram(tmp_path / "w.png", wake_us, period_us=2000.0),
        plots.plot_exec_parts(
            tmp_path / "e.png",
            rng.exponential(150.0, n),
            {"decode": {"p50": 10.0, "p99": 50.0, "max": 90.0}, "sim": {"p50": 100.0}},
            period_us=2000.0,
        ),
        plots.plot_latency_histogram(tmp_path / "l.png", rng.exponential(900.0, 60)),
    ]
    assert all(_is_png(p) for p in written)


def test_histograms_of_no_samples_still_write_a_file(tmp_path: Path) -> None:
    path = plots.plot_latency_histogram(tmp_path / "empty.png", np.zeros(0))
    assert _is_png(path)


def test_interpolator_plot_checks_lengths(tmp_path: Path) -> None:
    t_s = np.arange(10) * 0.002
    series = plots.JointSeries(
        title="x", t_s=t_s, target=np.zeros(10), commands={"ruckig": np.ones(10)}
    )
    assert _is_png(plots.plot_interpolators(tmp_path / "i.png", [series, series]))
    with pytest.raises(InputError, match="pid"):
        plots.JointSeries(title="x", t_s=t_s, target=np.zeros(10), commands={"pid": np.ones(9)})
