"""The PNG plots of one demo run, from `measurement.demo.run_summary.analyse`'s result."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PLOT_CARTESIAN", "PLOT_EXEC", "PLOT_JOINTS", "PLOT_LATENCY", "PLOT_WAKE", "write"]

from run_files.names import PLOT_EXEC, PLOT_JOINTS, PLOT_LATENCY, PLOT_WAKE

PLOT_CARTESIAN = "cartesian.png"
"""ik mode only: the flange's target vs reached position."""


def _flange_positions(joints: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    from c5g_client.profile import load_profile
    from comau_description.kinematics.fk import forward

    geometry = load_profile().geometry
    return np.array([forward(q, geometry)[0] for q in joints])


def write(
    out: Path,
    analysis: dict[str, Any],
    *,
    mode: str = "joints",
    names: Sequence[str] | None = None,
) -> list[str]:
    """Write the run's plots into `out`; returns their file names. `names` (another robot's
    joints) titles the joint plot, without the Comau's limits and Cartesian plot."""
    from c5g_client.profile import load_profile
    from measurement.plots import figures as plots
    from measurement.plots import timing as timing_plots

    traj = analysis["trajectory"]
    report = analysis["report"]
    period_us = float(report["period_s"]) * 1e6
    profile = load_profile()
    e2e = analysis["end_to_end"]
    period_ns = round(period_us * 1000)
    phase_us = ((e2e.sent_ns - int(analysis.get("t0_ns", 0))) % period_ns) / 1000.0
    written = [
        plots.plot_joints(
            out / PLOT_JOINTS,
            traj["t_s"],
            traj["target"],
            traj["cmd"],
            traj["meas"],
            low_rad=None if names else profile.position_min_rad,
            high_rad=None if names else profile.position_max_rad,
            names=names,
        ),
        timing_plots.plot_wake_histogram(
            out / PLOT_WAKE,
            traj["wake_us"],
            period_us=period_us,
            t_s=traj["t_s"],
            exec_us=traj["exec_us"],
        ),
        timing_plots.plot_exec_parts(
            out / PLOT_EXEC, traj["exec_us"], report.get("exec_parts_us", {}), period_us=period_us
        ),
        timing_plots.plot_latency_histogram(
            out / PLOT_LATENCY,
            e2e.latency_ns / 1000.0,
            note="t0 estimated" if analysis["t0_source"] != "report" else "",
            phase_us=phase_us if analysis["t0_source"] != "none" else None,
            period_us=period_us,
        ),
    ]
    if mode == "ik" and not names:
        written.append(
            plots.plot_cartesian(
                out / PLOT_CARTESIAN,
                traj["t_s"],
                _flange_positions(traj["target"]),
                _flange_positions(traj["meas"]),
            )
        )
    return [p.name for p in written]
