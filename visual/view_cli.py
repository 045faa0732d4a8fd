"""`teleop-view`: a live 3-D view of the robot (and the operator) in the browser.

    teleop-view --client HOST:PORT [--robot {comau,nao}] [--server HOST:PORT] [--frames FILE]
                [--preview FILE.jpg] [--port 8080] [--host 127.0.0.1] [--rate-hz 30]
                [--arm {left,right}] [--duration S]

Reads the client's state stream (``c5g-client --state-port``, ``nao-client --state-port`` with
``--robot nao``: the NAO's URDF and arm joints, and its walk from the stream's floor pose) and,
with ``--server``, the
server's packet stream as an ordinary client; ``--frames`` follows the server's frame log
(``teleop-server --frame-log``) for the operator's stick figure; ``--preview`` shows the server's
preview image (``teleop-server --preview``: the camera's view with the pose estimator's
landmarks) in the side panel (`visual.camera_panel`). Serves the page (viser: its
JavaScript is in the wheel, no network needed) on ``http://HOST:PORT``, loopback by default.
Runs until Ctrl-C or ``--duration``, then prints the update rate and what the stream cost.

Exit codes: 0 stopped; 1 the page cannot be served (port in use); 2 usage.
"""

from __future__ import annotations

import argparse
import signal
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kits import DEFAULT_ROBOT, ROBOTS
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.parser import ArgumentParser
from visual.errors import ViewError

EXIT_OK = 0
EXIT_FAILURE = 1
MIN_RATE_HZ = 1.0
MAX_RATE_HZ = 60.0
"""The browser draws at most ~60 frames/s: updating faster only costs."""


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="teleop-view", description="Show the robot live, in 3-D, in a browser.")
    p.add_argument(
        "--client",
        required=True,
        metavar="HOST:PORT",
        help="the client's state stream (c5g-client or nao-client --state-port)",
    )
    p.add_argument(
        "--robot",
        choices=ROBOTS,
        default=DEFAULT_ROBOT,
        help=f"the robot of the state stream (its URDF and joints; {DEFAULT_ROBOT})",
    )
    p.add_argument(
        "--server",
        metavar="HOST:PORT",
        help="the server's packet stream: show the operator's target",
    )
    p.add_argument(
        "--frames",
        type=Path,
        metavar="FILE",
        help="the server's frame log (--frame-log): show the operator's skeleton",
    )
    p.add_argument(
        "--preview",
        type=Path,
        metavar="FILE.jpg",
        help="the server's preview image (--preview): show the camera's view with its landmarks",
    )
    p.add_argument("--host", default="127.0.0.1", help="address of the page (127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="port of the page, 0 = any (8080)")
    p.add_argument("--rate-hz", type=float, default=30.0, help="scene updates per second (30)")
    p.add_argument(
        "--arm", choices=("left", "right"), default="left", help="the operator's driving arm (left)"
    )
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (never)")
    return p


def _check_port_free(host: str, port: int) -> None:
    """viser would silently take the next port: refuse a busy one first, with its reason."""
    if port == 0:
        return
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise ViewError(f"cannot serve the page on {host}:{port}: {exc.strerror}") from exc


def _newest_packet(stream: Any) -> Any:
    """The newest packet of what was fed (the view applies it), or None."""
    packet = stream.take()
    if packet is not None:
        stream.mark_applied()
    return packet


def _feeds(args: argparse.Namespace) -> tuple[Any, Any]:
    from protocol import PacketStream
    from protocol.state import state_reader
    from visual.feeds import StreamFeed, parse_address

    state = StreamFeed(
        parse_address(args.client, "--client"),
        state_reader,
        lambda r: r.next_message(),
        lambda r: r.broken,
        name="state-feed",
    )
    packets = None
    if args.server is not None:
        packets = StreamFeed(
            parse_address(args.server, "--server"),
            PacketStream,
            _newest_packet,
            lambda s: s.framing_lost,
            name="packet-feed",
        )
    return state, packets


def _describe(robot: str) -> Any:
    """The robot's description (`kits.describe`); ViewError when its kit cannot load it."""
    from kits import describe
    from lpc.errors import LpcError

    try:
        return describe(robot)
    except LpcError as exc:
        raise ViewError(str(exc)) from exc


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-view`; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        if not MIN_RATE_HZ <= args.rate_hz <= MAX_RATE_HZ:
            raise UsageError(f"--rate-hz must be in {MIN_RATE_HZ:g} … {MAX_RATE_HZ:g}")
        if not 0 <= args.port < 65536:
            raise UsageError("--port must be in 0 … 65535")
        if args.duration is not None and not args.duration > 0:
            raise UsageError("--duration must be positive")
        state, packets = _feeds(args)
    except (UsageError, ValueError) as exc:
        print(f"teleop-view: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _serve(args, state, packets)
    except ViewError as exc:
        print(f"teleop-view: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        signal.signal(signal.SIGTERM, previous)


def _serve(args: argparse.Namespace, state: Any, packets: Any) -> int:
    import viser

    from run_files.frame_tail import FrameLogTail
    from visual.view import LiveView

    description = _describe(args.robot)
    _check_port_free(args.host, args.port)
    server = viser.ViserServer(host=args.host, port=args.port, verbose=False)
    frames = FrameLogTail(args.frames).start() if args.frames is not None else None
    view = camera = None
    try:
        if args.port and server.get_port() != args.port:
            raise ViewError(f"cannot serve the page on {args.host}:{args.port}: in use")
        state.start()
        if packets is not None:
            packets.start()
        view = LiveView(
            server,
            state,
            rate_hz=args.rate_hz,
            description=description,
            packets=packets,
            frames=frames,
            arm=args.arm,
        ).start()
        if args.preview is not None:
            from visual.camera_panel import CameraPanel

            camera = CameraPanel(server, args.preview).start()
        print(
            f"teleop-view: http://{args.host}:{server.get_port()}/ "
            f"(client state stream {args.client})",
            flush=True,
        )
        deadline = None if args.duration is None else time.monotonic() + args.duration
        try:
            while deadline is None or time.monotonic() < deadline:
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass
        stats, feed = view.stats(), state.stats()
        print(
            f"teleop-view: {stats.updates} updates in {stats.elapsed_s:.1f} s "
            f"({stats.rate_hz:.1f} Hz, each {1e3 * stats.update_cost_s:.2f} ms); "
            f"state stream: {feed.messages} messages, {feed.bytes} bytes "
            f"({feed.bytes / max(stats.elapsed_s, 1e-9) / 1e3:.1f} kB/s), "
            f"{feed.connects} connects, {feed.errors} errors",
            flush=True,
        )
    finally:
        if camera is not None:
            camera.close()
        if view is not None:
            view.close()
        state.close()
        if packets is not None:
            packets.close()
        if frames is not None:
            frames.close()
        server.stop()
    return EXIT_OK
