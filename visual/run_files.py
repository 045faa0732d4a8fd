"""A finished run's files, read once and aligned per tick, for the renderer and the exporter.

A run folder (what `teleop-demo` writes) holds the client's ``trajectory.csv`` and
``client_report.json`` and, when the server was started with ``--frame-log``, ``frames.jsonl``:
the skeleton frame of each packet, joined here to the ticks by ``seq`` (the newest applied
packet of a tick). Ticks before the first applied packet have no frame. The files' names,
formats and readers are `run_files`'; their errors become `RunFilesError` here.

The robot that made the run is the report's ``robot`` (the kit's name; `kits.describe` gives
its description), else the demo summary's, else ``comau`` (a run from before the report named
it). The CSV of a robot with a floating base adds its floor pose and the posture commanded
(`lpc.kit.BASE_COLUMNS`, `lpc.kit.POSTURE_COLUMN`): kept here per tick.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from kits import DEFAULT_ROBOT
from run_files.errors import RunFileError
from run_files.frame_log import Points, is_mirrored, read_frame_log, record_points
from run_files.names import FRAME_LOG, REPORT, SUMMARY, TRAJECTORY
from run_files.report import read_report
from run_files.trajectory import JOINTS, read_trajectory_arrays
from visual.errors import RunFilesError

__all__ = ["Points", "Run", "load_run"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Run:
    """One run's tick record (radians, seconds) and the skeleton frame of each packet."""

    folder: Path
    t_s: FloatArray
    seq: IntArray
    target: FloatArray
    cmd: FloatArray
    meas: FloatArray
    wake_us: FloatArray
    exec_us: FloatArray
    report: Mapping[str, Any]
    frames: Mapping[int, Points]
    """Skeleton points by packet seq (empty when the run has no frame log)."""
    mode: str = "joints"
    """The packet mode of the run (``summary.json``), ``joints`` when unknown."""
    robot: str = DEFAULT_ROBOT
    """The robot kit that made the run (the module docstring says where from)."""
    floor: FloatArray | None = None
    """Per tick: the floor pose x (m), y (m), yaw (rad) of a robot with a floating base."""
    posture: IntArray | None = None
    """Per tick: the posture commanded (an index into the robot's postures), when recorded."""
    mirror: bool = False
    """The robot was the operator's mirror image (the frame log or ``summary.json`` says so);
    False: the same heading."""

    def __post_init__(self) -> None:
        n = self.t_s.shape[0]
        for name in ("target", "cmd", "meas"):
            if getattr(self, name).shape != (n, JOINTS):
                raise RunFilesError(f"{self.folder}: {name} is not {n} x {JOINTS}")
        if self.floor is not None and self.floor.shape != (n, 3):
            raise RunFilesError(f"{self.folder}: the floor pose is not {n} x 3")
        if self.posture is not None and self.posture.shape != (n,):
            raise RunFilesError(f"{self.folder}: the posture column has not {n} values")

    @property
    def ticks(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def period_s(self) -> float:
        """The loop's period: the report's, else the CSV's first step (2 ms for one tick)."""
        period = self.report.get("period_s")
        if isinstance(period, int | float) and period > 0:
            return float(period)
        return float(self.t_s[1] - self.t_s[0]) if self.ticks > 1 else 0.002

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if self.ticks else 0.0

    def frame_at(self, tick: int) -> Points | None:
        """The skeleton that drove tick `tick` (its newest applied packet's frame), if logged."""
        return self.frames.get(int(self.seq[tick]))

    def tick_at(self, t_s: float) -> int:
        """The last tick at or before `t_s` (the first tick before the run)."""
        return max(0, int(np.searchsorted(self.t_s, t_s, side="right")) - 1)


def _frames(path: Path) -> tuple[dict[int, Points], bool]:
    """The frame log's points by seq, and whether the run was mirrored."""
    if not path.exists():
        return {}, False
    try:
        records = read_frame_log(path)
    except (OSError, ValueError) as exc:
        raise RunFilesError(f"cannot read the frame log {path}: {exc}") from exc
    frames: dict[int, Points] = {}
    for record in records:
        try:
            frames[int(record["seq"])] = record_points(record)
        except (TypeError, ValueError, IndexError) as exc:
            raise RunFilesError(f"{path}: seq {record['seq']}: bad point ({exc})") from exc
    return frames, is_mirrored(records)


def load_run(folder: str | Path) -> Run:
    """Read a run folder; RunFilesError (one line) when a needed file is missing or bad."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RunFilesError(f"{folder}: not a run folder")
    trajectory = folder / TRAJECTORY
    if not trajectory.exists():
        raise RunFilesError(f"{folder}: no {TRAJECTORY} (was the client run with --trajectory?)")
    try:
        columns = read_trajectory_arrays(trajectory)
        report = read_report(folder / REPORT) if (folder / REPORT).exists() else {}
        summary = read_report(folder / SUMMARY) if (folder / SUMMARY).exists() else {}
    except RunFileError as exc:
        raise RunFilesError(str(exc)) from exc
    if columns["t_s"].shape[0] == 0:
        raise RunFilesError(f"{trajectory}: no ticks")
    robot = report.get("robot") or summary.get("robot") or DEFAULT_ROBOT
    frames, mirrored = _frames(folder / FRAME_LOG)
    return Run(
        folder=folder,
        report=report,
        frames=frames,
        mirror=mirrored or summary.get("mirror") is True,
        mode=str(summary.get("mode", "joints")),
        robot=str(robot),
        **columns,
    )
