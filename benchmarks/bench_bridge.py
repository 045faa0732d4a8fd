"""`teleop-bridge`'s figures: latency and throughput to zenoh, rclpy and Foxglove, its cost to
the LPC's state step, eight ROS 2 subscribers behind the bridge's own (router-less) zenoh peer,
and a JointTrajectory's points from ROS 2 to the server's packets.

1. Latency: a state stream at 100 Hz (a sender thread here, each message stamped with its send
   time on the monotonic clock) -> the bridge (a process, ``--ros both``) -> a zenoh subscriber
   of ``/joint_states`` and a Foxglove WebSocket client (both here) and an ordinary rclpy
   subscriber (a process of its own, on the default middleware: `bridge_rclpy`), all in the same
   run. Latency = arrival on the wall clock - the message's stamp (the send time mapped to the
   wall clock exactly, same machine): p50, p99, max, and the rates. Target: p99 <= 5 ms at
   100 Hz. ``--rclpy-alone`` adds the same with the bridge through rclpy alone, the rclpy
   subscriber its only reader (1b).
2. The LPC's state step: the client's loop built here (as ``bench_state_stream.py`` does, real
   link, Ruckig, pybullet at 2 ms) with the state stream off, with one plain observer, and with
   the bridge as its observer; blocks interleaved. The state part's p99 and the tick's p99: the
   bridge must cost what one observer costs.
3. Fan-out: eight zenoh sessions (a process of their own) connect to the bridge's
   ``--zenoh-listen`` peer, no router, and count every topic for a while: each at its rate.
4. Trajectories: ``teleop-server --source ros2:.../joint_trajectory``, JointTrajectory messages
   through rclpy (a rclpy publisher of its own process) and on zenoh; for each point, its
   packet's arrival at a TCP client here minus the point's due time (header stamp +
   time_from_start): an upper bound of "due -> sent". Target: p99 <= one server period.

Without rclpy (no ``ros2`` extra, no sourced ROS 2), or with ``--no-rclpy`` (the bridge on zenoh
alone), the rclpy parts are left out, said so.

    python benchmarks/bench_bridge.py [--quick] [--seconds S] [--skip-step] [--trajectories N]
                                      [--no-rclpy] [--rclpy-alone]

The load average is printed beside the figures. Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
for path in (REPO_ROOT, REPO_ROOT / "benchmarks"):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

import bridge_rclpy  # noqa: E402

from measurement.processes import free_port  # noqa: E402
from protocol.state import StateMessage, encode_state  # noqa: E402

RATE_HZ = 100.0
TARGET_P99_MS = 5.0
SUBSCRIBERS = 8
HOME = (0.0, 0.0, -1.57, 0.0, 0.5, 0.0)
START_TIMEOUT_S = 30.0
WARM_UP_S = 1.0
"""Messages of the first second are not counted."""
LISTENER_SLACK_S = 5.0
"""The rclpy subscriber runs this much longer than the counted window (its start, the warm-up)."""
TRAJECTORY_POINTS = 10


def rclpy_available() -> bool:
    """rclpy imports here: the ros2 extra or a sourced ROS 2."""
    return importlib.util.find_spec("rclpy") is not None


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (5 min {five:.2f}) on {os.cpu_count()} CPUs"


def _bridge(
    state_port: int, zenoh: str, fox_port: int | None, ros_domain: int | None = None
) -> subprocess.Popen[bytes]:
    """The bridge on zenoh, or (`ros_domain`) on zenoh and through rclpy in that domain."""
    fox = ["--foxglove-port", str(fox_port)] if fox_port is not None else ["--no-foxglove"]
    ros = [] if ros_domain is None else ["--ros", "both", "--ros-domain-id", str(ros_domain)]
    return subprocess.Popen(
        [sys.executable, "-m", "ros2_bridge", "--client", f"127.0.0.1:{state_port}",
         "--zenoh-listen", zenoh, *ros, *fox],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip


def _wait_line(process: subprocess.Popen[bytes], text: bytes) -> str:
    """The bridge's first line (stderr) holding `text`."""
    assert process.stderr is not None
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if text in line:
            return line.decode(errors="replace").strip()
        if not line:
            break
    raise RuntimeError(f"the bridge did not say {text!r}")


def _stop(process: subprocess.Popen[bytes]) -> None:
    process.send_signal(2)
    try:
        process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()


class StateSender:
    """A state stream peer at `rate_hz`: every message's release is its send time."""

    def __init__(self, rate_hz: float) -> None:
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen()
        self.port = int(self.listener.getsockname()[1])
        self.period_ns = round(1e9 / rate_hz)
        self.stop = threading.Event()
        self.sent = 0
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        conn, _ = self.listener.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        next_ns = time.monotonic_ns()
        tick = 0
        with conn:
            while not self.stop.is_set():
                next_ns += self.period_ns
                while (left := next_ns - time.monotonic_ns()) > 0:
                    time.sleep(left / 1e9)
                angle = 0.5 * np.sin(tick / 100.0)
                joints = (angle, *HOME[1:])
                message = StateMessage(
                    tick=tick, release_ns=time.monotonic_ns(), seq=tick, modality=1,
                    holding=False, faulted=False, link_up=True, override_pct=100.0,
                    deadline_misses=0, measured_rad=joints, commanded_rad=joints,
                    velocity_rad_s=(0.0,) * 6, target_rad=joints,
                )  # fmt: skip
                try:
                    conn.sendall(encode_state(message))
                except OSError:
                    return
                tick += 1
                self.sent += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        self.listener.close()


def _stamp_ns(cdr: bytes) -> int:
    # JointState: 4 bytes encapsulation, then header.stamp (int32 sec, uint32 nanosec)
    sec, nanosec = np.frombuffer(cdr, dtype="<i4", count=2, offset=4)
    return int(sec) * 1_000_000_000 + int(np.uint32(nanosec))


def _stats(name: str, latencies_ns: list[int], seconds: float) -> str:
    if not latencies_ns:
        return f"{name:<22} no messages"
    ms = np.array(latencies_ns) / 1e6
    return (
        f"{name:<22} {len(ms) / seconds:7.1f} {np.percentile(ms, 50):8.2f} "
        f"{np.percentile(ms, 99):8.2f} {ms.max():8.2f}"
    )


def _verdicts(rows: list[tuple[str, list[int]]], target_ms: float) -> None:
    for name, values in rows:
        if values:
            p99 = float(np.percentile(np.array(values) / 1e6, 99))
            verdict = "reached" if p99 <= target_ms else "NOT reached"
            print(f"target p99 <= {target_ms:.3g} ms to {name}: {verdict} ({p99:.2f} ms)")


def latency(seconds: float, with_rclpy: bool) -> None:
    import tempfile

    import zenoh

    from ros2_wire import types
    from ros2_wire.rmw_zenoh import topic_key
    from tests.foxglove_client import open_session

    sender = StateSender(RATE_HZ)
    zenoh_port, fox_port = free_port(), free_port()
    endpoint = f"tcp/127.0.0.1:{zenoh_port}"
    ros_domain = bridge_rclpy.domain(0) if with_rclpy else None
    bridge = _bridge(sender.port, endpoint, fox_port, ros_domain)
    zenoh_ns: list[int] = []
    fox_ns: list[int] = []
    rclpy_ns: list[int] = []
    middleware = ""
    listener = None
    out_dir = tempfile.TemporaryDirectory()
    rclpy_out = Path(out_dir.name) / "rclpy.jsonl"
    try:
        if with_rclpy:
            middleware = _wait_line(bridge, b"through rclpy").split(" through rclpy ")[1]
            middleware = middleware.split(":")[0].strip("()")  # "(rmw_fastrtps_cpp): /joint..."
        _wait_line(bridge, b"Foxglove:")
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("connect/endpoints", json.dumps([endpoint]))
        config.insert_json5("listen/endpoints", "[]")
        config.insert_json5("scouting/multicast/enabled", "false")
        session = zenoh.open(config)
        key = topic_key(ros_domain or 0, "/joint_states", types.message_type(types.JOINT_STATE))
        subscriber = session.declare_subscriber(
            key, lambda s: zenoh_ns.append(time.time_ns() - _stamp_ns(s.payload.to_bytes()))
        )
        fox = open_session(f"ws://127.0.0.1:{fox_port}")
        fox.wait_for_channels({"/joint_states"}, 10.0)
        fox.subscribe(["/joint_states"])
        fox_stop = threading.Event()

        def read_fox() -> None:
            while not fox_stop.is_set():
                try:
                    frame = fox.connection.recv(timeout=0.2)
                except TimeoutError:
                    continue
                except Exception:  # the bench's end closes the socket
                    return
                if isinstance(frame, bytes) and frame[0] == 1:
                    log_time = int.from_bytes(frame[5:13], "little")
                    fox_ns.append(time.time_ns() - log_time)

        reader = threading.Thread(target=read_fox, daemon=True)
        reader.start()
        _wait_line(bridge, b"connected")
        if ros_domain is not None:  # its own process, matched before the counted window
            listener = bridge_rclpy.start_listener(
                ros_domain, WARM_UP_S + seconds + LISTENER_SLACK_S, rclpy_out
            )
        time.sleep(WARM_UP_S)  # warm-up, not counted
        zenoh_ns.clear()
        fox_ns.clear()
        from_ns = time.time_ns()
        time.sleep(seconds)
        to_ns = time.time_ns()
        counted_z, counted_f = list(zenoh_ns), list(fox_ns)
        fox_stop.set()
        subscriber.undeclare()
        session.close()
        reader.join(timeout=2)
        fox.close()
        if listener is not None:
            bridge_rclpy.stop(listener)
            listener = None
            rclpy_ns = bridge_rclpy.listener_latencies(rclpy_out, from_ns, to_ns)
    finally:
        if listener is not None:
            bridge_rclpy.stop(listener)
        sender.close()
        _stop(bridge)
        out_dir.cleanup()
    print(f"## 1. latency: state message -> ROS 2 subscriber, {RATE_HZ:g} Hz, {seconds:g} s")
    if with_rclpy:
        print(f"# rclpy: an rclpy subscriber in a process of its own, on {middleware}")
    print(f"{'to':<22} {'msg/s':>7} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8}")
    print(_stats("zenoh /joint_states", counted_z, seconds))
    if with_rclpy:
        print(_stats("rclpy /joint_states", rclpy_ns, seconds))
    print(_stats("Foxglove /joint_states", counted_f, seconds))
    rows = [("zenoh", counted_z), ("rclpy", rclpy_ns), ("Foxglove", counted_f)]
    _verdicts(rows, TARGET_P99_MS)
    print(f"# {_load()}")


def rclpy_alone(seconds: float) -> None:
    """Part 1 with the bridge through rclpy alone (``--ros rclpy --no-foxglove``) and the rclpy
    subscriber its only reader: what a user on the default middleware alone sees."""
    import tempfile

    sender = StateSender(RATE_HZ)
    ros_domain = bridge_rclpy.domain(2)
    bridge = subprocess.Popen(
        [sys.executable, "-m", "ros2_bridge", "--client", f"127.0.0.1:{sender.port}",
         "--ros", "rclpy", "--ros-domain-id", str(ros_domain), "--no-foxglove"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    listener = None
    rclpy_ns: list[int] = []
    with tempfile.TemporaryDirectory() as out_dir:
        rclpy_out = Path(out_dir) / "rclpy.jsonl"
        try:
            _wait_line(bridge, b"connected")
            listener = bridge_rclpy.start_listener(
                ros_domain, WARM_UP_S + seconds + LISTENER_SLACK_S, rclpy_out
            )
            time.sleep(WARM_UP_S)
            from_ns = time.time_ns()
            time.sleep(seconds)
            to_ns = time.time_ns()
            bridge_rclpy.stop(listener)
            listener = None
            rclpy_ns = bridge_rclpy.listener_latencies(rclpy_out, from_ns, to_ns)
        finally:
            if listener is not None:
                bridge_rclpy.stop(listener)
            sender.close()
            _stop(bridge)
    print(f"## 1b. latency, the bridge through rclpy alone (no zenoh, no Foxglove), "
          f"{RATE_HZ:g} Hz, {seconds:g} s")  # fmt: skip
    print(f"{'to':<22} {'msg/s':>7} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8}")
    print(_stats("rclpy /joint_states", rclpy_ns, seconds))
    _verdicts([("rclpy alone", rclpy_ns)], TARGET_P99_MS)
    print(f"# {_load()}")


def trajectories(count: int, with_rclpy: bool) -> None:
    transports = ("rclpy", "zenoh") if with_rclpy else ("zenoh",)
    results = {t: bridge_rclpy.trajectory_latency(count, TRAJECTORY_POINTS, t) for t in transports}
    period_ms = 1e3 * next(iter(results.values()))[2]
    print(
        f"## 4. JointTrajectory point due -> its packet at a TCP client of teleop-server, "
        f"{count} trajectories of {TRAJECTORY_POINTS} points "
        f"{bridge_rclpy.POINT_GAP_S * 1e3:g} ms apart, server period {period_ms:.1f} ms"
    )
    print(f"{'through':<22} {'packets':>9} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8}")
    rows = []
    for transport, (latencies, expected, _) in results.items():
        name = f"{transport} trajectory"
        rows.append((name, latencies))
        if not latencies:
            print(f"{name:<22} no packets (of {expected})")
            continue
        p50, p99, most = bridge_rclpy.percentiles_ms(latencies)
        packets = f"{len(latencies)}/{expected}"
        print(f"{name:<22} {packets:>9} {p50:8.2f} {p99:8.2f} {most:8.2f}")
    _verdicts(rows, period_ms)
    print(f"# {_load()}")


def fanout_counter(endpoint: str, seconds: float, sessions: int) -> int:
    """Run in its own process: `sessions` zenoh sessions count every data key of domain 0."""
    import zenoh

    counts: list[dict[str, int]] = [{} for _ in range(sessions)]
    opened = []
    for i in range(sessions):
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("connect/endpoints", json.dumps([endpoint]))
        config.insert_json5("listen/endpoints", "[]")
        config.insert_json5("scouting/multicast/enabled", "false")
        session = zenoh.open(config)

        def count(sample: Any, mine: dict[str, int] = counts[i]) -> None:
            topic = "/" + "/".join(str(sample.key_expr).split("/")[1:-2])
            mine[topic] = mine.get(topic, 0) + 1

        opened.append((session, session.declare_subscriber("0/**", count)))
    time.sleep(1.0)
    for mine in counts:
        mine.clear()
    time.sleep(seconds)
    snapshot = [dict(c) for c in counts]
    for session, subscriber in opened:
        subscriber.undeclare()
        session.close()
    print(json.dumps(snapshot), flush=True)
    return 0


def fanout(seconds: float) -> None:
    sender = StateSender(RATE_HZ)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    bridge = _bridge(sender.port, endpoint, None)
    try:
        _wait_line(bridge, b"node ")
        counter = subprocess.run(
            [sys.executable, __file__, "--fanout-counter", endpoint, "--seconds", str(seconds)],
            capture_output=True, timeout=seconds + 120, check=True,
        )  # fmt: skip
    finally:
        sender.close()
        _stop(bridge)
    counts = json.loads(counter.stdout.decode().strip().splitlines()[-1])
    topics = sorted({t for c in counts for t in c})
    print(f"## 3. {SUBSCRIBERS} zenoh subscribers behind the bridge's peer (no router), "
          f"state at {RATE_HZ:g} Hz, {seconds:g} s: messages/s per subscriber")  # fmt: skip
    print(f"{'subscriber':<11}" + "".join(f"{t:>20}" for t in topics))
    for i, c in enumerate(counts):
        print(f"{i + 1:<11}" + "".join(f"{c.get(t, 0) / seconds:20.1f}" for t in topics))
    print(f"# {_load()}")


def _step_block(
    shared: Any, observer: str | None, cpu: int, realtime_cpu_others: Any
) -> tuple[np.ndarray, np.ndarray]:
    """One block of the client's loop on the shared link and robot (as bench_state_stream's
    `run_variant`): no state stream, or one whose single observer is `observer`."""
    import bench_state_stream as bss

    from lpc.assembly import assemble
    from lpc.stats import PARTS

    config = shared.config
    if observer is not None:
        config = config.model_validate(
            {**config.model_dump(), "state_port": free_port(), "state_rate_hz": RATE_HZ}
        )
    assembled = assemble(config, shared.robot, link=shared.parts.link, sim=shared.parts.sim)
    process = None
    with assembled:
        state, loop = assembled.parts.state, assembled.loop
        if state is not None:
            address = f"127.0.0.1:{state.port}"
            command = (
                [sys.executable, bss.__file__, "--observer", address]
                if observer == "1 observer"
                else [sys.executable, "-m", "ros2_bridge", "--client", address,
                      "--zenoh-listen", f"tcp/127.0.0.1:{free_port()}", "--foxglove-port", "0"]
            )  # fmt: skip
            process = subprocess.Popen(
                command, start_new_session=True, preexec_fn=realtime_cpu_others,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )  # fmt: skip
            until = time.monotonic() + START_TIMEOUT_S
            while state.observers < 1 and time.monotonic() < until:
                state.poll(1, 0, time.monotonic_ns(), 0, "CRCOPEN_LISTEN", 0, 0)
                time.sleep(0.01)
        try:
            loop.run()
        finally:
            assembled.close()
            if process is not None:
                _stop(process)
    log = loop.recorder.log()
    exec_ns = (log.end_ns - log.start_ns).astype(np.int64)
    return exec_ns, log.part_ns[:, PARTS.index("state")].astype(np.int64)


def step_cost(rounds: int, block_s: float, realtime: bool = True) -> None:
    import bench_state_stream as bss

    from c5g_client.config import ClientConfig
    from c5g_client.kit import ComauKit
    from lpc.assembly import assemble
    from lpc.link import Link
    from lpc.realtime import RealtimeSettings, realtime_session
    from measurement.processes import wait_for_listener

    cpu = max(os.sched_getaffinity(0))
    port = free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "teleop_server", "--source", "synthetic", "--port", str(port),
         "--log-level", "WARNING"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        preexec_fn=bss._off_cpu(cpu),
    )  # fmt: skip
    variants = ("off", "1 observer", "bridge")
    results: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {v: [] for v in variants}
    try:
        if not wait_for_listener(port, server, START_TIMEOUT_S):
            raise RuntimeError("teleop-server did not listen")
        config = ClientConfig(port=port, period_ms=bss.PERIOD_MS, duration_s=block_s)
        shared = assemble(config, ComauKit.from_config(config))  # the link and robot of all
        link = shared.parts.link
        assert isinstance(link, Link)
        deadline = time.monotonic() + START_TIMEOUT_S
        while not link.connected and time.monotonic() < deadline:
            link.poll(time.monotonic_ns())
            time.sleep(0.001)
        with realtime_session(RealtimeSettings(realtime=realtime, cpu=cpu)) as sched:
            for r in range(rounds):
                for i in range(len(variants)):  # each round starts one variant later
                    name = variants[(i + r) % len(variants)]
                    observer = None if name == "off" else name
                    results[name].append(_step_block(shared, observer, cpu, bss._off_cpu(cpu)))
        shared.close()
    finally:
        server.terminate()
        server.wait(timeout=10)
    print(f"## 2. the LPC's state step, {rounds} rounds of {block_s:g} s per variant at "
          f"{bss.PERIOD_MS:g} ms, state stream {RATE_HZ:g} Hz; "
          f"scheduling {sched.policy}")  # fmt: skip
    print(f"{'variant':<12} {'exec p50':>9} {'exec p99':>9} {'state p50':>10} "
          f"{'state p99':>10} (us)")  # fmt: skip
    merged = {}
    for name, blocks in results.items():
        exec_ns = np.concatenate([b[0] for b in blocks])
        state_ns = np.concatenate([b[1] for b in blocks])
        merged[name] = state_ns
        print(f"{name:<12} {bss._pct(exec_ns, 50):9.1f} {bss._pct(exec_ns, 99):9.1f} "
              f"{bss._pct(state_ns, 50):10.2f} {bss._pct(state_ns, 99):10.2f}")  # fmt: skip
    one, bridge = merged["1 observer"], merged["bridge"]
    print(
        f"bridge against one observer: state part p99 {bss._pct(bridge, 99):.2f} us against "
        f"{bss._pct(one, 99):.2f} us ({bss._pct(bridge, 99) - bss._pct(one, 99):+.2f} us)"
    )
    print(f"# {_load()}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="short runs (5 s, 1 round of 2 s)")
    parser.add_argument("--seconds", type=float, default=None, help="latency and fan-out (20)")
    parser.add_argument("--rounds", type=int, default=None, help="state step rounds (3)")
    parser.add_argument("--block-s", type=float, default=None, help="state step block (4)")
    parser.add_argument("--skip-step", action="store_true", help="no state step measurement")
    parser.add_argument("--no-rclpy", dest="rclpy", action="store_false",
                        help="leave rclpy out: the bridge on zenoh alone")  # fmt: skip
    parser.add_argument("--rclpy-alone", action="store_true",
                        help="also part 1 with the bridge through rclpy alone")  # fmt: skip
    parser.add_argument("--trajectories", type=int, default=None,
                        help="JointTrajectory messages per transport (20)")  # fmt: skip
    parser.add_argument("--no-realtime", dest="realtime", action="store_false",
                        help="no SCHED_FIFO for the loop")  # fmt: skip
    parser.add_argument("--fanout-counter", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    seconds = args.seconds or (5.0 if args.quick else 20.0)
    if args.fanout_counter:
        return fanout_counter(args.fanout_counter, seconds, SUBSCRIBERS)
    with_rclpy = args.rclpy and rclpy_available()
    if not with_rclpy:
        why = "--no-rclpy" if not args.rclpy else "rclpy does not import: no ros2 extra"
        print(f"# rclpy: left out ({why})")
    print(f"# bench_bridge: {_load()}")
    latency(seconds, with_rclpy)
    if with_rclpy and args.rclpy_alone:
        rclpy_alone(seconds)
    if not args.skip_step:
        step_cost(
            args.rounds or (1 if args.quick else 3), args.block_s or (2.0 if args.quick else 4.0)
        )
    fanout(seconds)
    trajectories(args.trajectories or (5 if args.quick else 20), with_rclpy)
    return 0


if __name__ == "__main__":
    sys.exit(main())
