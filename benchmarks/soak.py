"""Soak: `teleop-server --source synthetic` and `c5g-client` together for a long run (`make soak`).

Both are started as real processes on a free loopback port; the resident memory (VmRSS from
``/proc/PID/status``) of each is sampled once the client's loop runs, every ``--sample-s`` seconds
and just before the client ends. Printed at the end: RSS at start and end and its growth for both
processes, the client's ticks, deadline misses, skipped releases, latency percentiles, packet
accounting (``received = applied + superseded + stale + ignored + rejected``) and link counters;
the same as JSON in ``--out`` (default: a new temporary directory, also holding the client report).

The client's per-tick record is allocated (and touched) for the whole duration when it starts, so
it is part of the starting RSS, not of the growth. Figures, not assertions: exit status 0 when the
pair ran to the end and the accounting identity held, 1 otherwise.

Usage: ``python benchmarks/soak.py --duration-s 600 [--rate-hz 30] [--no-realtime] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from measurement.processes import console_script, free_port, wait_for_listener

DEFAULT_DURATION_S = 600.0
DEFAULT_SAMPLE_S = 10.0
# The client imports pybullet and Ruckig and allocates its tick record before the loop starts;
# the first sample is taken after this, so that the start figure is the running client's.
CLIENT_WARMUP_S = 3.0
# The last sample is taken this long before the client's duration ends (it exits right after).
END_MARGIN_S = 1.0
SERVER_START_TIMEOUT_S = 20.0
EXIT_TIMEOUT_S = 60.0
PACKET_KEYS = ("applied", "superseded", "stale", "ignored", "rejected")


def rss_kib(pid: int) -> int | None:
    """VmRSS of `pid` in KiB (None once the process is gone)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return None


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="soak.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--duration-s", type=float, default=DEFAULT_DURATION_S,
                   help=f"client run time (default {DEFAULT_DURATION_S:g})")  # fmt: skip
    p.add_argument("--sample-s", type=float, default=DEFAULT_SAMPLE_S,
                   help=f"RSS sampling interval (default {DEFAULT_SAMPLE_S:g})")  # fmt: skip
    p.add_argument("--rate-hz", type=float, default=30.0,
                   help="synthetic operator frame rate (default 30, the tracker's)")  # fmt: skip
    p.add_argument("--mode", choices=["joints", "ik"], default="joints", help="packet mode")
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=True,
                   help="the client's real-time set-up (default on, as the client)")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, help="JSON summary (default: a temp dir)")
    args = p.parse_args(argv)
    if args.duration_s <= CLIENT_WARMUP_S + END_MARGIN_S:
        p.error(f"--duration-s must exceed {CLIENT_WARMUP_S + END_MARGIN_S:g}")
    if args.sample_s <= 0 or args.rate_hz <= 0:
        p.error("--sample-s and --rate-hz must be positive")
    return args


def _sample(samples: list[dict[str, Any]], t0: float, pids: dict[str, int]) -> None:
    row: dict[str, Any] = {"t_s": round(time.monotonic() - t0, 3)}
    for name, pid in pids.items():
        row[f"{name}_rss_kib"] = rss_kib(pid)
    samples.append(row)


def _growth(samples: list[dict[str, Any]], key: str) -> dict[str, Any]:
    values = [s[key] for s in samples if s[key] is not None]
    if not values:
        return {"start_kib": None, "end_kib": None, "growth_kib": None, "max_kib": None}
    return {
        "start_kib": values[0],
        "end_kib": values[-1],
        "growth_kib": values[-1] - values[0],
        "max_kib": max(values),
    }


def run(args: argparse.Namespace) -> int:
    workdir = Path(tempfile.mkdtemp(prefix="soak-"))
    out = args.out or workdir / "soak.json"
    report_path = workdir / "client-report.json"
    port = free_port()
    server_cmd = [
        *console_script("teleop-server"), "--source", "synthetic", "--rate", str(args.rate_hz),
        "--mode", args.mode, "--port", str(port), "--log-level", "WARNING",
    ]  # fmt: skip
    client_cmd = [
        *console_script("c5g-client"), "--port", str(port), "--duration", str(args.duration_s),
        "--report", str(report_path), "--no-status",
        "--realtime" if args.realtime else "--no-realtime",
    ]  # fmt: skip
    server_log = (workdir / "server.log").open("wb")
    client_log = (workdir / "client.log").open("wb")
    server = subprocess.Popen(server_cmd, stdout=server_log, stderr=subprocess.STDOUT)
    client: subprocess.Popen[bytes] | None = None
    samples: list[dict[str, Any]] = []
    try:
        if not wait_for_listener(port, server, SERVER_START_TIMEOUT_S):
            raise RuntimeError(f"teleop-server did not listen on {port} (exit {server.poll()})")
        client = subprocess.Popen(client_cmd, stdout=client_log, stderr=subprocess.STDOUT)
        t0 = time.monotonic()
        pids = {"server": server.pid, "client": client.pid}
        print(
            f"soak: {args.duration_s:g} s, server pid {server.pid}, client pid {client.pid}, "
            f"port {port}, output in {workdir}",
            flush=True,
        )
        time.sleep(CLIENT_WARMUP_S)
        _sample(samples, t0, pids)
        last_sample_at = args.duration_s - END_MARGIN_S
        next_at = CLIENT_WARMUP_S + args.sample_s
        while next_at < last_sample_at and client.poll() is None:
            time.sleep(max(0.0, next_at - (time.monotonic() - t0)))
            _sample(samples, t0, pids)
            row = samples[-1]
            print(
                f"  t={row['t_s']:7.1f} s  server {row['server_rss_kib']} KiB  "
                f"client {row['client_rss_kib']} KiB",
                flush=True,
            )
            next_at += args.sample_s
        time.sleep(max(0.0, last_sample_at - (time.monotonic() - t0)))
        _sample(samples, t0, pids)
        client_rc = client.wait(timeout=args.duration_s + EXIT_TIMEOUT_S)
    finally:
        if client is not None and client.poll() is None:
            client.kill()
            client.wait()
        if server.poll() is None:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(timeout=EXIT_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
        server_log.close()
        client_log.close()
    report = json.loads(report_path.read_text()) if report_path.exists() else {}
    packets = report.get("packets", {})
    identity = bool(packets) and packets["received"] == sum(packets[k] for k in PACKET_KEYS)
    summary = {
        "duration_s": args.duration_s,
        "rate_hz": args.rate_hz,
        "mode": args.mode,
        "realtime": args.realtime,
        "client_exit": client_rc,
        "rss": {
            "server": _growth(samples, "server_rss_kib"),
            "client": _growth(samples, "client_rss_kib"),
        },
        "samples": samples,
        "ticks": report.get("ticks"),
        "deadline_misses": report.get("deadline_misses"),
        "max_consecutive_misses": report.get("max_consecutive_misses"),
        "skipped_releases": report.get("skipped_releases"),
        "wake_latency_us": report.get("wake_latency_us"),
        "exec_time_us": report.get("exec_time_us"),
        "packets": packets,
        "accounting_identity_holds": identity,
        "link": report.get("link"),
        "scheduling": report.get("scheduling"),
        "faults": report.get("faults"),
        "client_report": str(report_path),
    }
    out.write_text(json.dumps(summary, indent=2) + "\n")
    _print_summary(summary, out)
    return 0 if client_rc == 0 and identity else 1


def _print_summary(summary: dict[str, Any], out: Path) -> None:
    print(f"soak: {summary['duration_s']:g} s, client exit {summary['client_exit']}")
    for name in ("server", "client"):
        r = summary["rss"][name]
        print(
            f"  {name:6s} RSS start {r['start_kib']} KiB, end {r['end_kib']} KiB, "
            f"growth {r['growth_kib']} KiB, max {r['max_kib']} KiB"
        )
    ticks = summary["ticks"]
    nominal = round(summary["duration_s"] / 0.002) if ticks is not None else None
    print(
        f"  ticks {ticks} (nominal {nominal}), deadline misses {summary['deadline_misses']}, "
        f"max consecutive {summary['max_consecutive_misses']}, "
        f"skipped releases {summary['skipped_releases']}"
    )
    print(f"  wake latency us {summary['wake_latency_us']}")
    print(f"  exec time us    {summary['exec_time_us']}")
    p = summary["packets"]
    if p:
        print(
            f"  packets received {p['received']} = applied {p['applied']} + superseded "
            f"{p['superseded']} + stale {p['stale']} + ignored {p['ignored']} + rejected "
            f"{p['rejected']}: {'holds' if summary['accounting_identity_holds'] else 'BROKEN'}"
        )
    print(f"  link {summary['link']}, faults {summary['faults']}")
    print(f"  summary written to {out}")


def main(argv: Sequence[str] | None = None) -> int:
    return run(parse_args(argv))


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main())
