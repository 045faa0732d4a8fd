"""`teleop-demo`: the server and the client as two real processes, then the run's numbers and plots.

    teleop-demo [--robot {comau,nao}] [--source SPEC] [--mode {joints,ik}] [--filter NAME]
                [--duration S] [--out DIR] [--no-realtime]

With ``--robot nao`` the pair is `teleop-server --robot nao` (with the bundled spoken script) and
`nao-client`; the summary adds the imitation's lag and the walk, the plots the walk commands and
the base's path (`measurement.nao_run`).

Starts `teleop-server` on a free port (from the bundled motion-capture recording by default,
replayed in a loop) and `c5g-client` against it for `--duration` seconds; the client ends by its
duration, the server by SIGINT, and both exit codes are checked. Then it joins the server's send
log with the client's tick record by ``seq`` for the end-to-end latency, prints a summary table
and writes, into `--out` (default a new folder under ``runs/``): both processes' logs, the
client's report and trajectory CSV, the send log, ``summary.json`` and the PNG plots.

Exit codes: 0 both processes ran and exited cleanly; 1 a process failed (its stderr tail is
printed) or the client raised a fault; 2 a usage error.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from measurement.errors import DemoError, MeasurementError
from measurement.processes import ManagedProcess, console_script
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.parser import ArgumentParser

EXIT_OK = 0
EXIT_FAILURE = 1
DEFAULT_DURATION_S = 20.0
STARTUP_TIMEOUT_S = 60.0
"""Allowance for either process to start (imports, loading a recording, pybullet) on a busy
machine, beyond the run's duration."""
SERVER_STOP_TIMEOUT_S = 15.0
"""How long the server may take to end after SIGINT (it flushes the clients and the send log)."""
PROGRESS_POLL_S = 0.1

# The files of a run, in the --out folder.
SERVER_STDOUT = "server.stdout.log"
SERVER_STDERR = "server.log"
CLIENT_STDOUT = "client.stdout.log"
CLIENT_STDERR = "client.log"
REPORT = "client_report.json"
TRAJECTORY = "trajectory.csv"
SEND_LOG = "send_log.txt"
SUMMARY = "summary.json"
PLOT_JOINTS = "joints.png"
PLOT_WAKE = "wake_latency_hist.png"
PLOT_EXEC = "exec_time_parts.png"
PLOT_LATENCY = "end_to_end_latency_hist.png"
PLOT_WALK = "walk.png"
CLIENT_OF_ROBOT = {"comau": "c5g-client", "nao": "nao-client"}


def build_parser() -> argparse.ArgumentParser:
    from teleop_server.sources import DEFAULT_BVH_PATH

    p = ArgumentParser(
        prog="teleop-demo",
        description="Run teleop-server and c5g-client as two processes and summarise the run.",
    )
    p.add_argument("--robot", choices=tuple(CLIENT_OF_ROBOT), default="comau",
                   help="comau: teleop-server and c5g-client; nao: teleop-server --robot nao "
                   "and nao-client (comau)")  # fmt: skip
    p.add_argument("--source", default=str(DEFAULT_BVH_PATH),
                   help="skeleton source: synthetic, FILE.jsonl or FILE.bvh "
                   "(default: the bundled motion capture, looped)")  # fmt: skip
    p.add_argument("--mode", choices=("joints", "ik"), default="joints",
                   help="packet mode (joints)")  # fmt: skip
    p.add_argument("--filter", choices=("moving-average", "one-euro", "none"),
                   default="moving-average",
                   help="the server's filter after retargeting (moving-average)")  # fmt: skip
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help=f"client run time in seconds ({DEFAULT_DURATION_S:g})")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: runs/<timestamp>)")  # fmt: skip
    p.add_argument("--interpolator", choices=("ruckig", "pid", "stop-and-go"), default="ruckig",
                   help="client interpolator (ruckig)")  # fmt: skip
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=True,
                   help="the client's real-time set-up (default on; degrades without "
                   "privileges)")  # fmt: skip
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the PNG plots")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: when stderr is a terminal)")  # fmt: skip
    return p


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


# ik mode: eq. 4.14's x offset (2000 mm) puts the base of the robot in front of an operator who
# stands about 1.5 m from the Kinect. The sources' virtual camera stands 2.5 m away, which would
# put the hand behind the robot's base, so the demo adds that metre (and lowers z by 0.2 m for a
# camera at chest height): the bundled recording is then reachable at every frame.
DEMO_IK_OFFSET_MM = ("3000", "0", "1000")


def _server_command(args: argparse.Namespace, out: Path) -> list[str]:
    command = [
        *console_script("teleop-server"),
        "--source", args.source, "--mode", args.mode,
        "--host", "127.0.0.1", "--port", "0",
        "--wait-clients", "1", "--loop-source",
        "--send-log", str(out / SEND_LOG), "--filter", args.filter,
    ]  # fmt: skip
    if args.robot == "nao":
        from measurement.nao_run import server_args

        command += server_args()
    if args.mode == "ik":
        command += ["--ik-offset-mm", *DEMO_IK_OFFSET_MM]
    return command


def _client_command(args: argparse.Namespace, out: Path, port: int) -> list[str]:
    command = [
        *console_script(CLIENT_OF_ROBOT[args.robot]),
        "--host", "127.0.0.1", "--port", str(port),
        "--duration", f"{args.duration:g}",
        "--report", str(out / REPORT), "--trajectory", str(out / TRAJECTORY),
        "--no-status",
    ]  # fmt: skip
    if args.robot == "comau":
        command += ["--interpolator", args.interpolator]
    if not args.realtime:
        command.append("--no-realtime")
    return command


def _wait_with_progress(
    client: ManagedProcess, server: ManagedProcess, duration_s: float, progress: bool
) -> int:
    """Wait for the client to end by its duration; DemoError if it or the server fails first."""
    from tqdm import tqdm

    started = time.monotonic()
    deadline = started + duration_s + STARTUP_TIMEOUT_S
    with tqdm(
        total=round(duration_s, 1),
        unit="s",
        desc="teleop-demo",
        disable=not progress,
        file=sys.stderr,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s",
    ) as bar:
        while True:
            code = client.wait(PROGRESS_POLL_S)
            bar.update(round(min(time.monotonic() - started, duration_s), 1) - bar.n)
            if code is not None:
                return code
            if server.returncode is not None:
                raise server.failure("exited during the run")
            if time.monotonic() > deadline:
                raise client.failure(f"did not finish within {duration_s + STARTUP_TIMEOUT_S:g} s")


def run_pair(
    args: argparse.Namespace, out: Path, progress: bool
) -> tuple[dict[str, int], dict[str, float]]:
    """Start the server, then the client; end the client by its duration and the server by
    SIGINT. Returns both exit codes and the CPUs' steal time during the client's run (%); both
    processes are gone when it returns or raises."""
    from measurement.steal import cpu_times, steal_percent

    with ManagedProcess(
        "teleop-server",
        _server_command(args, out),
        stdout_path=out / SERVER_STDOUT,
        stderr_path=out / SERVER_STDERR,
    ) as server:
        port = server.wait_for_port(STARTUP_TIMEOUT_S)
        with ManagedProcess(
            CLIENT_OF_ROBOT[args.robot],
            _client_command(args, out, port),
            stdout_path=out / CLIENT_STDOUT,
            stderr_path=out / CLIENT_STDERR,
        ) as client:
            before = cpu_times()
            client_code = _wait_with_progress(client, server, args.duration, progress)
            steal = steal_percent(before, cpu_times())
        server_code = server.stop(signal.SIGINT, SERVER_STOP_TIMEOUT_S)
        if server_code is None:
            raise server.failure(f"did not stop within {SERVER_STOP_TIMEOUT_S:g} s of SIGINT")
        if client_code not in (0, 1) or not (out / REPORT).exists():
            raise client.failure("failed")
        if server_code != 0:
            raise server.failure("failed")
    return {"teleop-server": server_code, CLIENT_OF_ROBOT[args.robot]: client_code}, steal


def _write_plots(out: Path, analysis: dict[str, Any]) -> list[str]:
    from measurement import plots

    traj = analysis["trajectory"]
    report = analysis["report"]
    period_us = float(report["period_s"]) * 1e6
    names = None
    if "walk" in analysis:
        from nao_client.profile import ARM_JOINTS

        names = ARM_JOINTS
    written = [
        plots.plot_joints(
            out / PLOT_JOINTS, traj["t_s"], traj["target"], traj["cmd"], traj["meas"], names=names
        ),
        plots.plot_wake_histogram(out / PLOT_WAKE, traj["wake_us"], period_us=period_us),
        plots.plot_exec_parts(
            out / PLOT_EXEC, traj["exec_us"], report.get("exec_parts_us", {}), period_us=period_us
        ),
        plots.plot_latency_histogram(
            out / PLOT_LATENCY,
            analysis["end_to_end"].latency_ns / 1000.0,
            note="t0 estimated" if analysis["t0_source"] != "report" else "",
        ),
    ]
    if "walk" in analysis:
        written.append(plots.plot_walk(out / PLOT_WALK, traj["t_s"], analysis["walk"]))
    return [p.name for p in written]


def _interrupt_on_sigterm(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-demo`; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        if not args.duration > 0:
            raise UsageError("--duration must be positive")
        if args.robot == "nao" and args.mode != "joints":
            raise UsageError("--robot nao streams arm angles: --mode does not apply")
    except UsageError as exc:
        print(f"teleop-demo: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    from measurement.run_summary import analyse, format_table, summary_json

    progress = sys.stderr.isatty() if args.progress is None else bool(args.progress)
    # SIGTERM like Ctrl-C: both children are stopped on the way out, none is left behind.
    previous = signal.signal(signal.SIGTERM, _interrupt_on_sigterm)
    try:
        out = _out_dir(args.out)
        print(f"teleop-demo: writing to {out}", file=sys.stderr)
        codes, steal = run_pair(args, out, progress)
        analysis = analyse(out / REPORT, out / TRAJECTORY, out / SEND_LOG)
        if args.robot == "nao":
            from measurement.nao_run import nao_analysis

            analysis["walk"], nao = nao_analysis(args.source, out, analysis)
        files = sorted(p.name for p in out.iterdir())
        if args.plots:
            files = sorted({*files, *_write_plots(out, analysis)})
        summary = summary_json(args, analysis, codes, files=[*files, SUMMARY], steal_pct=steal)
        summary["robot"] = args.robot
        if args.robot == "nao":
            summary["nao"] = nao
        (out / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    except MeasurementError as exc:
        print(f"teleop-demo: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("teleop-demo: interrupted (both processes stopped)", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(format_table(summary))
    if args.robot == "nao":
        from measurement.nao_run import format_nao

        print(format_nao(summary["nao"]))
    if codes[CLIENT_OF_ROBOT[args.robot]] != 0:
        print("teleop-demo: the client raised a fault (see faults above)", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK
