"""`teleop-view`: a live 3-D view of the robot (and the operator) in the browser.

    teleop-view --client HOST:PORT [--robot {comau,nao}] [--server HOST:PORT] [--frames FILE]
                [--preview FILE.jpg] [--port 8080] [--host 127.0.0.1] [--rate-hz 30]
                [--arm {left,right}] [--duration S]
    teleop-view --config FILE.toml [flags that override it] [--print-config]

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
from typing import Any

from teleop_cli.errors import EXIT_USAGE
from teleop_cli.model_cli import ModelCommandLine
from visual.errors import ViewError
from visual.view_config import ViewConfig

EXIT_OK = 0
EXIT_FAILURE = 1
__all__ = ["EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]

COMMAND_LINE = ModelCommandLine(
    ViewConfig,
    prog="teleop-view",
    description="Show the robot live, in 3-D, in a browser. Every flag is a key of the --config "
    "file.",
)


def build_parser() -> argparse.ArgumentParser:
    """The view's argument parser (its flags are `ViewConfig`'s fields)."""
    return COMMAND_LINE.build_parser()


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


def _feeds(settings: ViewConfig | argparse.Namespace) -> tuple[Any, Any]:
    """The state feed and, with ``--server``, the packet feed, not started (of a configuration,
    or of what `build_parser`'s parser returned)."""
    from protocol import PacketStream
    from protocol.state import state_reader
    from stream_feed.address import parse_address
    from stream_feed.feed import StreamFeed

    config = (
        settings
        if isinstance(settings, ViewConfig)
        else COMMAND_LINE.from_namespace(settings).config
    )
    state = StreamFeed(
        parse_address(config.client, "--client"),
        state_reader,
        lambda r: r.next_message(),
        lambda r: r.broken,
        name="state-feed",
    )
    packets = None
    if config.server is not None:
        packets = StreamFeed(
            parse_address(config.server, "--server"),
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
    parsed = COMMAND_LINE.parse_or_status(argv)
    if isinstance(parsed, int):
        return parsed
    config = parsed.config
    state, packets = _feeds(config)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _serve(config, state, packets)
    except ViewError as exc:
        print(f"teleop-view: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        signal.signal(signal.SIGTERM, previous)


def _serve(config: ViewConfig, state: Any, packets: Any) -> int:
    import viser

    from run_files.frame_tail import FrameLogTail
    from visual.view import LiveView

    description = _describe(config.robot)
    _check_port_free(config.host, config.port)
    server = viser.ViserServer(host=config.host, port=config.port, verbose=False)
    frames = FrameLogTail(config.frames).start() if config.frames is not None else None
    view = camera = None
    try:
        if config.port and server.get_port() != config.port:
            raise ViewError(f"cannot serve the page on {config.host}:{config.port}: in use")
        state.start()
        if packets is not None:
            packets.start()
        view = LiveView(
            server,
            state,
            rate_hz=config.rate_hz,
            description=description,
            packets=packets,
            frames=frames,
            arm=config.arm,
        ).start()
        if config.preview is not None:
            from visual.camera_panel import CameraPanel

            camera = CameraPanel(server, config.preview).start()
        print(
            f"teleop-view: http://{config.host}:{server.get_port()}/ "
            f"(client state stream {config.client})",
            flush=True,
        )
        deadline = None if config.duration_s is None else time.monotonic() + config.duration_s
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
