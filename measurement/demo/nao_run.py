"""`teleop-demo --robot nao`: what differs from the Comau's run, and the NAO figures of a run.

The pair is `teleop-server --robot nao` (the bundled spoken script, `NAO_DEMO_COMMANDS`, beside
the gestures) and `nao-client`. On top of the common summary (ticks, deadlines, packets,
end-to-end latency, tracking) a NAO run gives:

- **the imitation's lag**: the delay that best aligns the measured arm joints with the
  *unfiltered* retargeted angles (`measurement.analysis.tracking.operator_lag`, the Comau's
  operator-to-robot lag; every arm joint that moves counts), so it counts the filter, the link and
  the arms' constant speed. The reference is
  rebuilt offline: the run's frames are the source's, in order (a looped source starts again),
  each entered the pipeline at its ``frame_ns`` of the server's send log (the frame's `a` and `w`
  share it); their raw angles (`ArmRetargeter`, clamped into NAO's limits as the client clamps its
  targets) held from that time on give the reference at each tick;
- **the walk**: the time standing, the distance the base went, its final pose, the commands;
- **the plots**: the arm joints by name and the walk commands over time with the base's path.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from measurement.analysis.tracking import OperatorLag, operator_lag

FloatArray = npt.NDArray[np.float64]

NAO_DEMO_COMMANDS = (
    Path(__file__).resolve().parents[2] / "teleop_server" / "data" / "nao_demo_commands.txt"
)
MAX_LAG_S = 2.0
"""The longest delay searched: far beyond a 20-frame mean (0.32 s) and the arms' speed limit."""


def server_args(commands: Path = NAO_DEMO_COMMANDS) -> list[str]:
    """The flags `teleop-server` takes for a NAO run."""
    return ["--robot", "nao", "--commands", str(commands)]


def read_walk(path: Path) -> dict[str, FloatArray]:
    """The walk and base columns of a NAO trajectory CSV."""
    from nao_client.sim import WALK_COLUMNS
    from run_files.trajectory import read_trajectory

    columns = read_trajectory(path)
    return {name: columns[name] for name in WALK_COLUMNS}


def _logged_frames(frame_log: Path) -> Iterator[Any]:
    """The frames of a run's frame log, once each (a frame's packets share its record)."""
    from run_files.frame_log import read_frame_log
    from teleop_server.skeleton import SkeletonFrame

    previous = None
    for record in read_frame_log(frame_log):
        key = (record["t"], record.get("capture_ns"))
        if key != previous:
            previous = key
            yield SkeletonFrame(t_s=float(record["t"]), joints=record["joints"])


def _frames(source: str, noise_mm: float, frame_log: Path | None = None) -> Iterator[Any]:
    """The source's frames in order, forever (the server replays it: --loop-source); those of
    the frame log for a camera or video run (a camera cannot be read twice)."""
    from teleop_server.sources import open_source

    if frame_log is not None:
        yield from _logged_frames(frame_log)
        return

    while True:
        count = 0
        for frame in open_source(source, noise_mm=noise_mm).frames():
            count += 1
            yield frame
        if count == 0:
            return


def reference_angles(
    source: str, frames: int, *, noise_mm: float = 0.0, frame_log: Path | None = None
) -> FloatArray:
    """The raw arm angles of the source's first `frames` frames that have both shoulders,
    clamped into NAO's limits: (frames, 6)."""
    from nao_client.profile import load_nao_profile
    from teleop_server.nao.arms import ArmRetargeter

    lower, upper = load_nao_profile().arm_limits_rad()
    arms = ArmRetargeter()
    out = np.zeros((frames, 6))
    k = 0
    for frame in _frames(source, noise_mm, frame_log):
        if k == frames:
            break
        values = arms.step(frame)
        if values is not None:
            out[k] = values
            k += 1
    return np.clip(out[:k], lower, upper)


def imitation_lag(
    *,
    source: str,
    frame_ns: npt.NDArray[np.int64],
    tick_ns: npt.NDArray[np.int64],
    meas: FloatArray,
    period_s: float,
    noise_mm: float = 0.0,
    frame_log: Path | None = None,
) -> OperatorLag | None:
    """How far the measured arm joints are behind the unfiltered retargeted arm angles; None
    when the run has too few ticks after the first frame."""
    frame_times = np.unique(frame_ns)
    reference = reference_angles(
        source, int(frame_times.size), noise_mm=noise_mm, frame_log=frame_log
    )
    frame_times = frame_times[: reference.shape[0]]
    index = np.searchsorted(frame_times, tick_ns, side="right") - 1
    valid = index >= 0
    if np.count_nonzero(valid) < 4:
        return None
    return operator_lag(
        meas[valid],
        reference[index[valid]],
        period_s,
        round(MAX_LAG_S / period_s),
        lag_joints=None,
    )


def walk_summary(t_s: FloatArray, walk: Mapping[str, FloatArray]) -> dict[str, Any]:
    """Time standing, the distance walked, the final pose and how often the command changed."""
    dt = np.diff(t_s, prepend=t_s[:1]) if t_s.size else t_s
    x, y = walk["base_x"], walk["base_y"]
    distance = float(np.hypot(np.diff(x), np.diff(y)).sum()) if x.size > 1 else 0.0
    command = np.column_stack([walk[k] for k in ("walk_vx", "walk_vy", "walk_omega", "posture")])
    changes = int(np.count_nonzero(np.any(np.diff(command, axis=0) != 0.0, axis=1)))
    return {
        "standing_s": float((dt * (walk["posture"] == 1.0)).sum()),
        "distance_m": distance,
        "final": {
            "x_m": float(x[-1]) if x.size else 0.0,
            "y_m": float(y[-1]) if y.size else 0.0,
            "yaw_deg": float(np.degrees(walk["base_yaw"][-1])) if x.size else 0.0,
        },
        "command_changes": changes,
    }


def spoken_counts(server_log: str) -> dict[str, int]:
    """The server's count of utterances obeyed and answered "repeat" (its shutdown line)."""
    obeyed = repeat = 0
    for line in server_log.splitlines():
        if "nao: heard " in line:
            if line.rstrip().endswith(": repeat"):
                repeat += 1
            else:
                obeyed += 1
    return {"obeyed": obeyed, "repeat": repeat}


def nao_analysis(
    source: str, out: Path, analysis: Mapping[str, Any], *, noise_mm: float = 0.0
) -> tuple[dict[str, FloatArray], dict[str, Any]]:
    """The walk columns and the ``nao`` part of ``summary.json`` of a run written to `out`."""
    from measurement.analysis.latency import read_send_log
    from measurement.demo.camera_run import is_media_source
    from run_files.names import FRAME_LOG, SEND_LOG, SERVER_STDERR, TRAJECTORY

    traj = analysis["trajectory"]
    report = analysis["report"]
    walk = read_walk(out / TRAJECTORY)
    period_s = float(report["period_s"])
    t0_ns = int(report.get("t0_ns") or 0)
    tick_ns = (t0_ns + np.round(traj["t_s"] * 1e9)).astype(np.int64)
    send = read_send_log(out / SEND_LOG)
    lag = imitation_lag(
        source=source,
        frame_ns=send.frame_ns,
        tick_ns=tick_ns,
        meas=traj["meas"],
        period_s=period_s,
        noise_mm=noise_mm,
        frame_log=out / FRAME_LOG if is_media_source(source) else None,
    )
    server_log = (out / SERVER_STDERR).read_text(encoding="utf-8", errors="replace")
    nao = {
        "imitation_lag_ms": lag.lag_ms if lag is not None else None,
        "imitation_lag": lag.as_dict() if lag is not None else None,
        "walk": walk_summary(traj["t_s"], walk),
        "spoken": spoken_counts(server_log),
        "client": report.get("nao", {}),
    }
    return walk, nao


def format_nao(nao: Mapping[str, Any]) -> str:
    """The NAO lines under the summary table."""
    walk = nao["walk"]
    final = walk["final"]
    lag = nao["imitation_lag_ms"]
    return "\n".join(
        [
            "  nao imitation lag    "
            + (f"{lag:.0f} ms" if lag is not None else "n/a")
            + " (measured arm joints against the unfiltered retargeted angles)",
            f"  nao walk             standing {walk['standing_s']:.1f} s, walked "
            f"{walk['distance_m']:.3f} m, {walk['command_changes']} command changes, ends at "
            f"x {final['x_m']:.3f} m y {final['y_m']:.3f} m yaw {final['yaw_deg']:.0f} deg",
            f"  nao spoken           {nao['spoken']['obeyed']} obeyed, "
            f"{nao['spoken']['repeat']} answered repeat",
        ]
    )
