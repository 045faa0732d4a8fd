"""`teleop-demo`: the server and the client as two real processes, then the run's numbers and plots.

    teleop-demo [--config FILE.toml] [flags that override it] [--print-config]
    teleop-demo [--robot {comau,nao}] [--source SPEC] [--noise-mm SIGMA] [--mode {joints,ik}]
                [--thesis] [--filter NAME] [--wrist NAME] [--mirror] [--duration S] [--out DIR]
                [--no-realtime] [--scene FILE] [--no-plots] [--no-video]

The flags are `DemoConfig`'s fields (`measurement.demo.config`); what differs by robot is its
entry in `measurement.demo.robots`.

With ``--robot nao`` the pair is `teleop-server --robot nao` (with the bundled spoken script) and
`nao-client`; the summary adds the imitation's lag and the walk, the plots the walk commands and
the base's path (`measurement.demo.nao_run`); the video and the MCAP file show the NAO (its URDF,
its arm joints, its posture and its walk: `visual`, which reads the robot from the client's report).

Starts `teleop-server` on a free port (the synthetic operator by default, whose arms move
deliberately; the bundled motion capture, a squat with little arm motion, with `--source
bundled-mocap` or its path; a recording is replayed in a loop) and `c5g-client` against it for
`--duration` seconds; the client ends by its duration, the server by SIGINT, and both exit codes
are checked. Then it joins the server's send log with the client's tick record by ``seq`` for the
end-to-end latency, prints a summary table and writes, into `--out` (default a new folder under
``runs/``): both processes' logs, the client's report and trajectory CSV, the send and frame
logs, ``summary.json``, the PNG plots, ``run.mcap`` (ROS 2 messages, `visual.mcap_export`) and
``run.mp4`` (`teleop-render` of the first seconds; ``--no-video`` skips it); it ends by listing
the files it wrote, the video first. In joints mode it also measures the operator-to-robot lag:
the operator's unfiltered joints of each packet's frame are recomputed from the same source
(`measurement.demo.operator_reference`) and aligned with the measured joints, and the arm error
(`measurement.analysis.arm_error`: how far the robot's forearm is from the operator's reach, its
flange from the operator's hand) of the targets and of the measured robot at the delay that best
aligns it, with the wrist's jumps (`run_summary.arm_figures_of_run`); in ik mode the flange's lag
behind the operator's unfiltered targets, in mm, and the longest stretch without a new target
(`measurement.demo.ik_run`). Both processes run with
their defaults (the One Euro filter and velocity feed-forward); `--thesis` runs the thesis's
settings instead (the moving average of eq. 4.13 on the server, no feed-forward on the client).

With ``--scene FILE`` a third process, ``c5g-collision`` (thesis 5.2.2), watches the client's
state stream (``--state-port``) with that scene and sends the speed override; its JSON summary
goes into the folder (``collision.json``, and ``summary.json``'s ``collision``) and the override's
time course into ``override.png``.

SIGINT or SIGTERM during the run stops the client with a SIGINT of its own, so that it writes the
report and CSV of what it ran; that partial run is analysed and kept like a whole one. A run that
fails before the client wrote a report leaves no folder behind (the error shows the logs' tail).

Exit codes: 0 both processes ran and exited cleanly; 1 a process failed (its stderr tail is
printed) or the client raised a fault; 2 a usage error (nothing is started, no folder made);
130 / 143 stopped by SIGINT / SIGTERM (the partial run analysed when the client had run).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from measurement.command_line import command_main
from measurement.demo.camera_run import is_media_source
from measurement.demo.config import VIDEO_S, DemoConfig, source_spec
from measurement.demo.pair import run_pair
from measurement.demo.robots import DEMO_ROBOTS
from measurement.demo.run_plots import (  # the plots' file names, as the demo's
    PLOT_CARTESIAN as PLOT_CARTESIAN,
)
from measurement.demo.run_plots import PLOT_EXEC as PLOT_EXEC
from measurement.demo.run_plots import PLOT_JOINTS as PLOT_JOINTS
from measurement.demo.run_plots import PLOT_LATENCY as PLOT_LATENCY
from measurement.demo.run_plots import PLOT_WAKE as PLOT_WAKE
from measurement.errors import DemoError, MeasurementError
from measurement.processes import free_port
from run_files.names import (
    CLIENT_STDERR,
    CLIENT_STDOUT,
    FRAME_LOG,
    MCAP,
    MONITOR_REPORT,
    MONITOR_STDERR,
    MONITOR_STDOUT,
    PLOT_OVERRIDE,
    PLOT_WALK,
    REPORT,
    SEND_LOG,
    SERVER_STDERR,
    SERVER_STDOUT,
    SUMMARY,
    TRAJECTORY,
    VIDEO,
)
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.output import write_stdout
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name

EXIT_OK = 0
EXIT_FAILURE = 1


PROG = "teleop-demo"
COMMAND_LINE = ModelCommandLine(
    DemoConfig,
    prog=PROG,
    description="Run teleop-server and a robot's client as two processes and summarise the run. "
    "Every flag is a key of the --config file.",
)


def build_parser() -> argparse.ArgumentParser:
    """The demo's argument parser (its flags are `DemoConfig`'s fields)."""
    return COMMAND_LINE.build_parser()


def _out_dir(requested: Path | None) -> Path:
    if requested is None:
        stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        requested = Path("runs") / stamp
        suffix = 1
        while requested.exists():
            suffix += 1
            requested = Path("runs") / f"{stamp}-{suffix}"
    try:
        requested.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DemoError(f"cannot create the output folder {requested}: {exc.strerror}") from exc
    return requested


def _write_plots(out: Path, analysis: dict[str, Any], config: DemoConfig) -> list[str]:
    from measurement.demo import run_plots
    from measurement.plots import figures as plots

    scene, mode = config.scene, config.mode
    extra = []
    if scene is not None:
        from run_files.trajectory import read_trajectory

        columns = read_trajectory(out / TRAJECTORY)
        monitor = json.loads((out / MONITOR_REPORT).read_text(encoding="utf-8"))
        extra.append(
            plots.plot_override(
                out / PLOT_OVERRIDE, columns["t_s"], columns["override_pct"],
                title=f"{scene.name}: min distance {monitor.get('min_distance_m')} m "
                f"({monitor.get('min_distance_link')} / {monitor.get('min_distance_obstacle')})",
            )
        )  # fmt: skip
    if "walk" in analysis:
        extra.append(plots.plot_walk(out / PLOT_WALK, analysis["trajectory"]["t_s"],
                                     analysis["walk"]))  # fmt: skip
    joint_names = DEMO_ROBOTS[config.robot].joint_names
    names = joint_names() if joint_names is not None else None
    written = run_plots.write(out, analysis, mode=mode, names=names)
    return [*written, *(p.name for p in extra)]


def _listing(names: set[str]) -> list[str]:
    """The run's files as the demo lists them: the video first, then by name."""
    return sorted(names, key=lambda name: (name != VIDEO, name))


def _write_visuals(out: Path, *, video: bool, progress: bool) -> None:
    """run.mcap always; the video unless --no-video. DemoError (one line) when either fails."""
    from visual.errors import VisualError
    from visual.mcap_export import export_mcap
    from visual.render_cli import render_run
    from visual.run_files import load_run

    try:
        export_mcap(load_run(out), out / MCAP)
        if video:
            render_run(out, out / VIDEO, duration_s=VIDEO_S, progress=progress)
    except VisualError as exc:
        raise DemoError(str(exc)) from exc


LOG_FILES = (
    SERVER_STDOUT, SERVER_STDERR, CLIENT_STDOUT, CLIENT_STDERR, SEND_LOG, FRAME_LOG, MONITOR_STDOUT,
    MONITOR_STDERR,
)  # fmt: skip


def _discard_logs_only(out: Path, created: bool) -> None:
    """A folder this run made that holds nothing but its logs is removed (what went wrong was
    printed with the logs' tail): only a run with a report leaves a folder."""
    if not created or (out / REPORT).exists():
        return
    for name in LOG_FILES:
        (out / name).unlink(missing_ok=True)
    with contextlib.suppress(OSError):  # not empty: something else is in it, keep it
        out.rmdir()


def _operator(args: DemoConfig, out: Path) -> dict[str, Any]:
    """The operator's side of the lag (for a robot whose entry says `operator_reference`; another
    has its own reference in its figures), as `run_summary.analyse`'s keywords: in joints mode the
    operator's joints and hand of every packet sent and the robot's limits; in ik mode the
    operator's unfiltered targets and the robot's geometry."""
    if not DEMO_ROBOTS[args.robot].operator_reference:
        return {}
    from measurement.analysis.latency import read_send_log

    send = read_send_log(out / SEND_LOG)
    if not len(send):
        return {}
    count = int(send.seq[-1])
    if is_media_source(args.source):  # a camera cannot be read twice: the frames it gave
        from measurement.demo.camera_run import operator_recording

        with tempfile.TemporaryDirectory() as folder:
            recording = operator_recording(out / FRAME_LOG, Path(folder) / "operator.jsonl")
            return _operator_of(args, str(recording), count)
    return _operator_of(args, source_spec(args.source), count)


def _operator_of(args: DemoConfig, spec: str, count: int) -> dict[str, Any]:
    """`_operator` of the frames of the source `spec` (the run's own, or a camera's recorded)."""
    from c5g_client.profile import load_profile

    profile = load_profile()
    if args.mode == "ik":
        from measurement.demo.ik_run import operator_targets_mm
        from measurement.demo.pair import DEMO_IK_OFFSET_MM

        x, y, z = (float(v) for v in DEMO_IK_OFFSET_MM)
        targets = operator_targets_mm(spec, count, noise_mm=args.noise_mm, ik_offset_mm=(x, y, z))
        return {"ik_targets": targets, "geometry": profile.geometry}
    from measurement.demo.operator_reference import operator_arm

    rows = operator_arm(
        spec, count, noise_mm=args.noise_mm, wrist=args.wrist or "continuous", mirror=args.mirror
    )
    return {"operator": rows.joints, "limits": profile, "arm": rows, "mirror": args.mirror}


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-demo`; returns the exit code."""
    return command_main(COMMAND_LINE, _run, argv)


def _run(args: DemoConfig) -> int:
    """One demo run with `args`; returns the exit code."""
    from measurement.demo.run_summary import analyse, format_table, summary_json

    robot = DEMO_ROBOTS[args.robot]

    progress = sys.stderr.isatty() if args.progress is None else bool(args.progress)
    out = args.out
    created = out is None or not out.exists()
    # SIGINT and SIGTERM alike: the client is stopped so that it writes its partial run, which
    # is analysed; both children are stopped on the way out, none is left behind.
    with interrupt_on_signals():
        try:
            out = _out_dir(args.out)
            state_port = free_port() if args.scene is not None else None
            print(f"teleop-demo: writing to {out}", file=sys.stderr)
            pair = run_pair(args, out, progress, state_port)
            analysis = analyse(
                out / REPORT, out / TRAJECTORY, out / SEND_LOG, **_operator(args, out)
            )
            figures = None
            if robot.figures is not None:
                figures = robot.figures.analyse(
                    source_spec(args.source), out, analysis, args.noise_mm
                )
            files = {p.name for p in out.iterdir()}
            if args.plots:
                files.update(_write_plots(out, analysis, args))
            files |= {MCAP, *([VIDEO] if args.video else [])}
            listed = _listing(files | {SUMMARY})
            summary = summary_json(args, analysis, pair.codes, files=listed, steal_pct=pair.steal)
            summary["robot"] = args.robot
            if is_media_source(args.source):
                from measurement.demo.camera_run import capture_latency

                summary["capture"] = capture_latency(out / FRAME_LOG)
            if robot.figures is not None:
                summary[robot.figures.key] = figures
            if pair.interrupted is not None:
                summary["interrupted_by"] = signal_name(pair.interrupted)
            if args.scene is not None:
                monitor_report = out / MONITOR_REPORT
                summary["collision"] = json.loads(monitor_report.read_text(encoding="utf-8"))
            (out / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            _write_visuals(out, video=args.video, progress=progress)
        except MeasurementError as exc:
            print(f"teleop-demo: error: {exc}", file=sys.stderr)
            if out is not None:
                _discard_logs_only(out, created)
            return EXIT_FAILURE
        except KeyboardInterrupt as exc:
            name = signal_name(exc)
            print(f"teleop-demo: stopped by {name}; both processes stopped, nothing analysed",
                  file=sys.stderr)  # fmt: skip
            if out is not None:
                _discard_logs_only(out, created)
            return interrupted_status(exc)
    write_stdout(format_table(summary) + "\n")
    if summary.get("capture") is not None:
        from measurement.demo.camera_run import format_capture

        write_stdout("\n".join(format_capture(summary["capture"])) + "\n")
    if robot.figures is not None:
        write_stdout(robot.figures.format(summary[robot.figures.key]) + "\n")
    write_stdout(f"teleop-demo: wrote {len(listed)} files in {out}:\n")
    write_stdout("".join(f"  {out / name}\n" for name in listed))
    if pair.interrupted is not None:
        ran_s = summary["client"].get("duration_s", 0.0)
        print(f"teleop-demo: stopped by {signal_name(pair.interrupted)}: the partial run "
              f"({ran_s:g} s of the client's) is analysed above and kept in {out}",
              file=sys.stderr)  # fmt: skip
        return interrupted_status(pair.interrupted)
    if pair.codes[robot.client] != 0:
        print("teleop-demo: the client raised a fault (see faults above)", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK
