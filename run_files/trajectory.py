"""The client's per-tick trajectory CSV (SPEC section 7): its columns and its readers.

One row per recorded tick: ``t_s`` (release minus release 0), ``seq`` (the newest applied
packet), the target, command and measured position of the six driven joints (rad), the wake-up
latency and the execution time (µs) and the speed override (%); then the columns a robot's kit
adds (a floating base's `BASE_COLUMNS`, the `POSTURE_COLUMN` commanded, the NAO's walk). The
writer is the LPC's (`lpc.report.write_trajectory`, after the run, from its tick record).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.packet import VALUE_COUNT
from run_files.errors import FileFormatError

__all__ = [
    "BASE_COLUMNS",
    "BASE_X_COLUMN",
    "BASE_YAW_COLUMN",
    "BASE_Y_COLUMN",
    "CSV_COLUMNS",
    "CSV_HEADER",
    "JOINTS",
    "POSTURE_COLUMN",
    "read_trajectory",
    "read_trajectory_arrays",
]

FloatArray = npt.NDArray[np.float64]

JOINTS = VALUE_COUNT
"""The joints the loop drives (a packet's six values), one column each of target, command and
measured."""
CSV_COLUMNS = (
    "t_s",
    "seq",
    *(f"target_{i}" for i in range(1, JOINTS + 1)),
    *(f"cmd_{i}" for i in range(1, JOINTS + 1)),
    *(f"meas_{i}" for i in range(1, JOINTS + 1)),
    "wake_us",
    "exec_us",
    "override_pct",
)
CSV_HEADER = ",".join(CSV_COLUMNS)
BASE_X_COLUMN = "base_x"
BASE_Y_COLUMN = "base_y"
BASE_YAW_COLUMN = "base_yaw"
BASE_COLUMNS = (BASE_X_COLUMN, BASE_Y_COLUMN, BASE_YAW_COLUMN)
"""The trajectory CSV's columns of a floating base, one value per tick: the floor point under
the robot (m, in the world's floor plane, where it started at 0, 0) and its heading (rad)."""
POSTURE_COLUMN = "posture"
"""The trajectory CSV's column of the posture commanded in a tick: an index into
`lpc.kit.Postures.names`."""


def read_trajectory(path: Path) -> dict[str, FloatArray]:
    """The CSV back as one float array per column (for tests and analysis scripts); OSError or
    ValueError when it cannot be read."""
    with path.open(encoding="ascii") as src:
        header = src.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def read_trajectory_arrays(path: Path) -> dict[str, Any]:
    """The trajectory CSV as arrays: t_s, seq, target/cmd/meas (ticks x 6), wake_us, exec_us, and
    floor (ticks x 3) and posture when the CSV has them (else None); FileFormatError (one line)
    when it cannot be read or misses a column."""
    try:
        columns = read_trajectory(path)
    except (OSError, ValueError) as exc:
        raise FileFormatError(f"cannot read the trajectory {path}: {exc}") from exc
    try:
        return {
            "t_s": columns["t_s"],
            "seq": columns["seq"].astype(np.int64),
            "target": np.column_stack([columns[f"target_{j}"] for j in range(1, JOINTS + 1)]),
            "cmd": np.column_stack([columns[f"cmd_{j}"] for j in range(1, JOINTS + 1)]),
            "meas": np.column_stack([columns[f"meas_{j}"] for j in range(1, JOINTS + 1)]),
            "wake_us": columns["wake_us"],
            "exec_us": columns["exec_us"],
            "floor": (
                np.column_stack([columns[name] for name in BASE_COLUMNS])
                if all(name in columns for name in BASE_COLUMNS)
                else None
            ),
            "posture": (
                np.rint(columns[POSTURE_COLUMN]).astype(np.int64)
                if POSTURE_COLUMN in columns
                else None
            ),
        }
    except KeyError as exc:
        raise FileFormatError(f"{path}: missing column {exc}") from exc
