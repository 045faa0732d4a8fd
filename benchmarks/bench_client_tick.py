"""The client's tick against a live server: execution time split into its parts and wake-up
latency, with and without SCHED_FIFO, in both packet modes, against cyclictest in the same run.

For each packet mode (``joints``, ``ik``) a ``teleop-server --source synthetic`` is started on a
free port, and ``c5g-client`` runs against it for the duration, once with ``--no-realtime``
(SCHED_OTHER, GC still frozen) and once with the real-time set-up (SCHED_FIFO 80, mlockall, one
CPU, cpu_dma_latency 0). The figures come from the client's own report: ``exec_time_us``,
``exec_parts_us`` (decode = link poll and packet decode, ik = the target stage with the inverse
kinematics of ``i`` packets, interp = the interpolator's step (Ruckig), sim = pybullet command,
step and read) and ``wake_latency_us``. ``cyclictest -i 2000 -m -p 80`` runs for the same number
of wake-ups on the same CPU, alone, as the reference.

    python benchmarks/bench_client_tick.py [--quick] [--duration S] [--cpu N]

Targets (issue): execution p99 <= 100 us, max <= 500 us; wake-up p99 within 1.2x cyclictest's.
Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from measurement.percentiles import (  # noqa: E402
    CyclictestResult,
    cyclictest_command,
    run_cyclictest,
)
from measurement.processes import free_port, wait_for_listener  # noqa: E402

BIN = Path(sys.executable).parent
FULL_DURATION_S = 30.0
QUICK_DURATION_S = 5.0
PERIOD_MS = 2.0
SERVER_START_TIMEOUT_S = 20.0
EXEC_P99_TARGET_US = 100.0
EXEC_MAX_TARGET_US = 500.0
WAKE_RATIO_TARGET = 1.2
KEYS = ("p50", "p90", "p99", "p999", "max")


def _script(name: str) -> str:
    exe = BIN / name
    return str(exe) if exe.exists() else name


def _run_client(
    mode: str, realtime: bool, duration_s: float, cpu: int | None, *, pin_server: bool = True
) -> dict[str, Any]:
    port = free_port()
    # The ROS-PC and the LPC are two machines on the real cell: the server is kept off the
    # client's CPU so that it does not evict the client's caches between ticks.
    others = set(os.sched_getaffinity(0)) - ({cpu} if cpu is not None else set())

    def off_the_client_cpu() -> None:
        if others and pin_server:
            os.sched_setaffinity(0, others)

    server = subprocess.Popen(
        [_script("teleop-server"), "--source", "synthetic", "--mode", mode, "--port", str(port),
         "--log-level", "WARNING"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        preexec_fn=off_the_client_cpu,
    )  # fmt: skip
    try:
        if not wait_for_listener(port, server, SERVER_START_TIMEOUT_S):
            raise RuntimeError(f"teleop-server did not listen on port {port}")
        with tempfile.TemporaryDirectory() as tmp:
            report_path = Path(tmp) / "report.json"
            command = [
                _script("c5g-client"), "--port", str(port), "--duration", str(duration_s),
                "--period-ms", str(PERIOD_MS), "--report", str(report_path), "--no-status",
            ]  # fmt: skip
            command.append("--realtime" if realtime else "--no-realtime")
            if cpu is not None:
                command += ["--cpu", str(cpu)]
            done = subprocess.run(
                command, capture_output=True, text=True, timeout=duration_s * 3 + 60, check=False
            )
            if done.returncode not in (0, 1):
                raise RuntimeError(f"c5g-client failed: {done.stderr.strip()[-500:]}")
            report: dict[str, Any] = json.loads(report_path.read_text())
            return report
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def _row(name: str, figures: dict[str, float]) -> str:
    return f"  {name:<34s}" + "".join(f"{figures[k]:>10.1f}" for k in KEYS)


def _print_client(label: str, report: dict[str, Any]) -> None:
    sched = report["scheduling"]
    print(
        f"{label}: ticks={report['ticks']} misses={report['deadline_misses']} "
        f"max_consecutive={report['max_consecutive_misses']} "
        f"skipped={report['skipped_releases']} applied={report['packets']['applied']} "
        f"ik_unreachable={report['packets'].get('ik_unreachable', 0)} "
        f"policy={sched['policy']}/{sched['priority']} mlockall={sched['mlockall']} "
        f"cpu={sched['cpu_affinity']} dma_latency={sched.get('cpu_dma_latency_us')}"
    )
    for note in sched.get("notes", []):
        print(f"  note: {note}")
    print("  " + " " * 34 + "".join(f"{k + ' us':>10s}" for k in KEYS))
    print(_row("wake-up latency", report["wake_latency_us"]))
    print(_row("execution (whole tick)", report["exec_time_us"]))
    for part, figures in report["exec_parts_us"].items():
        print(_row(f"  part {part}", figures))
    exec_us = report["exec_time_us"]
    verdict = (
        "met" if exec_us["p99"] <= EXEC_P99_TARGET_US and exec_us["max"] <= EXEC_MAX_TARGET_US
        else "NOT met"
    )  # fmt: skip
    print(
        f"  execution target (p99 <= {EXEC_P99_TARGET_US:g} us, max <= "
        f"{EXEC_MAX_TARGET_US:g} us): {verdict}"
    )


def _warm_parts(samples: int) -> None:
    """Each part called back to back in this process (caches warm, no sleep between calls): the
    intrinsic cost, against which the in-loop figures show what a sleeping period costs."""
    import numpy as np

    from c5g_client.interpolators import make_interpolator
    from c5g_client.link import Link
    from c5g_client.modality import Modality
    from c5g_client.profile import load_profile
    from c5g_client.sim import RobotSim
    from c5g_client.stats import percentiles_us
    from c5g_client.target import JointTargetStage
    from protocol import Mode, Packet

    profile = load_profile()
    home = profile.home_rad.copy()
    out = np.zeros(6)
    stage = JointTargetStage(profile, Modality.CRCOPEN_POS_ABSOLUTE)
    stage.enter(home)
    joint_packet = Packet(seq=1, values=tuple(home + 0.1), mode=Mode.JOINTS)
    pose_packet = Packet(seq=1, values=(700.0, 100.0, 1000.0, 0.0, 180.0, 0.0), mode=Mode.CARTESIAN)
    interp = make_interpolator("ruckig", profile, PERIOD_MS / 1000.0)
    interp.reset(home.copy())
    targets = [home + 0.2 * np.sin(np.arange(6) + k) for k in range(16)]
    with (
        socket.create_server(("127.0.0.1", 0)) as listener,
        RobotSim(profile, PERIOD_MS / 1000.0) as sim,
    ):
        link = Link("127.0.0.1", listener.getsockname()[1])
        while not link.connected:
            link.poll(time.monotonic_ns())
            time.sleep(0.001)
        peer, _ = listener.accept()
        counter = iter(range(1 << 62))

        def set_target() -> None:
            interp.set_target(targets[next(counter) % 16])

        def sim_part() -> None:
            sim.command(interp.position)
            sim.step()
            sim.read_positions(out)

        parts = (
            ("link poll, no data", lambda: link.poll(time.monotonic_ns())),
            ("target j (modality, clamp)", lambda: stage.compute(joint_packet, home, home, out)),
            ("target i (IK, modality, clamp)", lambda: stage.compute(pose_packet, home, home, out)),
            ("ruckig set_target (new target)", set_target),
            ("ruckig step", interp.step),
            ("pybullet command+step+read", sim_part),
        )
        print(f"parts back to back, {samples} calls each (warm caches):")
        print("  " + " " * 34 + "".join(f"{k + ' us':>10s}" for k in KEYS))
        for name, call in parts:
            times = np.empty(samples, dtype=np.int64)
            for i in range(samples):
                t = time.perf_counter_ns()
                call()
                times[i] = time.perf_counter_ns() - t
            print(_row(name, percentiles_us(times)))
        peer.close()
        link.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_client_tick", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_DURATION_S:g} s per run")
    parser.add_argument("--duration", type=float, default=None, metavar="S")
    parser.add_argument("--cpu", type=int, default=None, help="CPU for the FIFO runs (last)")
    parser.add_argument("--modes", nargs="+", default=["joints", "ik"], choices=["joints", "ik"])
    parser.add_argument("--server-anywhere", action="store_true",
                        help="let the server run on the client's CPU too")  # fmt: skip
    parser.add_argument("--no-cyclictest", action="store_true", help="skip the reference")
    parser.add_argument("--no-warm", action="store_true", help="skip the back-to-back parts")
    args = parser.parse_args(argv)
    duration_s = args.duration or (QUICK_DURATION_S if args.quick else FULL_DURATION_S)
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    ticks = round(duration_s * 1000.0 / PERIOD_MS)
    print(
        f"# bench_client_tick: {duration_s:g} s per run ({ticks} ticks at {PERIOD_MS:g} ms), "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}, client CPU {cpu}, "
        f"server {'anywhere' if args.server_anywhere else 'off the client CPU'}"
    )

    if not args.no_warm:
        _warm_parts(2000 if args.quick else 10000)
    cyclic: CyclictestResult | str = "skipped (--no-cyclictest)"
    if not args.no_cyclictest:
        cyclic = run_cyclictest(
            cyclictest_command(
                interval_us=int(PERIOD_MS * 1000), loops=ticks, priority=80, cpu=cpu
            ),
            timeout_s=duration_s * 3 + 30,
        )
    cyclic_p99: float | None = None
    if isinstance(cyclic, str):
        print(f"cyclictest -i 2000 -m -p 80 -a {cpu}: {cyclic}")
    else:
        figures = cyclic.percentiles_us()
        cyclic_p99 = figures["p99"]
        print(f"cyclictest -i 2000 -m -p 80 -a {cpu}: {cyclic.ticks} wake-ups")
        print("  " + " " * 34 + "".join(f"{k + ' us':>10s}" for k in KEYS))
        print(_row("wake-up latency", figures))

    for mode in args.modes:
        for realtime in (False, True):
            label = f"c5g-client {mode} {'SCHED_FIFO' if realtime else 'SCHED_OTHER'}"
            try:
                report = _run_client(
                    mode, realtime, duration_s, cpu, pin_server=not args.server_anywhere
                )
            except (RuntimeError, OSError, subprocess.TimeoutExpired) as exc:
                print(f"{label}: failed: {exc}")
                continue
            _print_client(label, report)
            if realtime and cyclic_p99:
                ratio = report["wake_latency_us"]["p99"] / cyclic_p99
                verdict = "met" if ratio <= WAKE_RATIO_TARGET else "NOT met"
                print(
                    f"  wake-up p99 / cyclictest p99 = {ratio:.2f} "
                    f"(target <= {WAKE_RATIO_TARGET:g}): {verdict}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
