"""The ROS-PC fan-out server: skeleton frames in, one 57-byte packet per frame out to every client.

One asyncio task produces, in one loop over the source as an async iterator: it takes the next
frame from the source (a ROS 2 source's joint commands are packets already), waits for the frame's
recorded time (``--pace realtime``: absolute deadlines ``start + (t - t0)`` on the monotonic clock,
so no drift) or only yields to the loop (``--pace none``), runs the retargeting pipeline, packs the
packet once and offers the same bytes, with the same ``seq``, to every connected client. A source
whose frames take time to compute (``blocking``: a camera or a video through the pose estimator)
is iterated in a worker thread (`teleop_server.serving.threaded_frames`); a ``live`` one (a camera,
or a video played at its own rate) delivers its frames in real time and is not paced again.

Back-pressure: the producer never awaits a client. Each connection (`teleop_server.serving.fanout`)
takes the bytes into a small transport buffer or its own bounded backlog (``--client-queue``,
default 256) where the oldest unsent packet is dropped for the newest, counted per client and logged
at disconnect; only the newest target matters to the robot, and a stuck client holds up no one.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import errno
import logging
import signal
import socket
import ssl
import time
from collections.abc import AsyncGenerator, Callable, Sequence

from protocol import Mode, pack
from run_files.frame_log import FrameLog
from run_files.send_log import SendLog
from teleop_server.contracts import FramePipeline, LiveSource, Source
from teleop_server.errors import ServerError
from teleop_server.serving.fanout import ClientConnection, ClientStats
from teleop_server.serving.pacing import DeadlineTimer
from teleop_server.serving.settings import ServingSettings
from teleop_server.serving.summary import ServerSummary, log_summary
from teleop_server.serving.threaded_frames import source_frames
from teleop_server.skeleton import SkeletonFrame

logger = logging.getLogger(__name__)

ONCE_DRAIN_TIMEOUT_S = 5.0
"""`--once`: how long to wait for clients to take their last packets before closing anyway."""
CLOSE_TIMEOUT_S = 1.0
"""How long a closing connection may take to flush before it is aborted."""
_POLL_S = 0.005
CLIENT_HISTORY = 64
"""Disconnected clients the shutdown summary lists: a connection storm keeps it bounded."""


class TeleopServer:
    """Serves one source to every client; `run()` returns when the run is over."""

    def __init__(
        self,
        settings: ServingSettings,
        *,
        source: Source | LiveSource,
        pipeline: FramePipeline,
        reopen: Callable[[], Source] | None = None,
        send_log: SendLog | None = None,
        frame_log: FrameLog | None = None,
        loop_name: str = "asyncio",
    ) -> None:
        self.settings = settings
        self._source = source
        self._pipeline = pipeline
        self._reopen = reopen
        self._send_log = send_log
        self._frame_log = frame_log
        self._loop_name = loop_name
        self._clients: list[ClientConnection] = []
        self._fanout: tuple[ClientConnection, ...] = ()
        self._history: collections.deque[ClientStats] = collections.deque(maxlen=CLIENT_HISTORY)
        self._served = 0
        self._refused = 0
        self._packets = 0
        self._without_values = 0
        self._late_sum_ns = 0
        self._late_max_ns = 0
        self._paced_frames = 0
        self._timer: DeadlineTimer | None = None
        self._enough_clients = asyncio.Event()
        self._stop = asyncio.Event()
        if settings.wait_clients == 0:
            self._enough_clients.set()

    # --- connections -------------------------------------------------------------------------

    def admit(self, client: ClientConnection, host: str) -> bool:
        """Called by a new connection: True to keep it, False to close it at once (logged)."""
        if not self.settings.admits(host):
            self._refused += 1
            logger.warning("refused %s: not in --allow", client.peer)
            return False
        limit = self.settings.max_clients
        if limit is not None and len(self._clients) >= limit:
            self._refused += 1
            logger.warning("refused %s: --max-clients %d reached", client.peer, limit)
            return False
        self._clients.append(client)
        self._fanout = tuple(self._clients)
        self._served += 1
        logger.info("client %s connected (%d connected)", client.peer, len(self._clients))
        if len(self._clients) >= self.settings.wait_clients:
            self._enough_clients.set()
        return True

    def release(self, client: ClientConnection, exc: Exception | None) -> None:
        """Called when an admitted connection is gone."""
        with contextlib.suppress(ValueError):
            self._clients.remove(client)
        self._fanout = tuple(self._clients)
        stats = client.stats()
        self._history.append(stats)
        reason = f" ({exc})" if exc is not None and not _closed_by_peer(exc) else ""
        extra = (
            f", discarded {stats.discarded_bytes} bytes it sent" if stats.discarded_bytes else ""
        )
        logger.info(
            "client %s disconnected%s: sent %d, dropped %d, unsent %d%s",
            stats.peer,
            reason,
            stats.sent,
            stats.dropped,
            stats.unsent,
            extra,
        )

    # --- the run -----------------------------------------------------------------------------

    def request_stop(self, signum: int | None = None) -> None:
        if signum is not None:
            logger.info("%s received: stopping", signal.Signals(signum).name)
        self._stop.set()

    async def run(self) -> ServerSummary:
        loop = asyncio.get_running_loop()
        with DeadlineTimer(loop) as timer:
            self._timer = timer
            try:
                return await self._run(loop)
            finally:
                self._timer = None

    async def _run(self, loop: asyncio.AbstractEventLoop) -> ServerSummary:
        server = await self._listen(loop)
        handled: list[signal.Signals] = []
        for signum in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
                loop.add_signal_handler(signum, self.request_stop, signum)
                handled.append(signum)
        producer = asyncio.create_task(self._produce(), name="producer")
        stopper = asyncio.create_task(self._stop.wait(), name="stop")
        try:
            await asyncio.wait({producer, stopper}, return_when=asyncio.FIRST_COMPLETED)
            if producer.done():
                producer.result()  # a SourceError mid-stream ends the run here
                if self.settings.once:
                    if self._served == 0:
                        logger.warning(
                            "--once: no client connected, the %d packets went to nobody "
                            "(--wait-clients N starts the source once N clients are connected)",
                            self._packets,
                        )
                    await self._drain(ONCE_DRAIN_TIMEOUT_S)
                else:
                    logger.info(
                        "source exhausted after %d packets; serving until SIGINT or SIGTERM",
                        self._packets,
                    )
                    await stopper
        finally:
            for task in (producer, stopper):
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await task
            server.close()
            await self._close_clients()
            for signum in handled:
                loop.remove_signal_handler(signum)
        summary = self.summary()
        waiting = None if self._enough_clients.is_set() else len(self._clients)
        log_summary(
            summary,
            source=self._source.name,
            wait_clients=self.settings.wait_clients,
            needs=self._pipeline.describe_needs(),
            waiting=waiting,
        )
        return summary

    async def _listen(self, loop: asyncio.AbstractEventLoop) -> asyncio.Server:
        host, port = self.settings.host, self.settings.port
        tls = self._tls_context()
        try:
            server = await loop.create_server(
                lambda: ClientConnection(
                    self,
                    queue_packets=self.settings.client_queue,
                    sndbuf_bytes=self.settings.sndbuf_bytes,
                ),
                host,
                port,
                ssl=tls,
            )
        except socket.gaierror as exc:
            raise ServerError(
                f"cannot listen on {host}:{port}: unknown host ({exc.strerror})"
            ) from exc
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                reason = "the port is already in use"
            elif exc.errno == errno.EADDRNOTAVAIL:
                reason = "the address is not one of this machine's"
            elif exc.errno == errno.EACCES:
                reason = "permission denied (ports below 1024 need privileges)"
            else:
                reason = exc.strerror or str(exc)
            raise ServerError(f"cannot listen on {host}:{port}: {reason}") from exc
        addresses = ", ".join(_format_address(s.getsockname()) for s in server.sockets)
        source = self._source.name
        logger.info(
            "listening on %s%s (loop %s); source %s, %s, filter %s, pace %s%s%s",
            addresses,
            " over TLS" if tls is not None else "",
            self._loop_name,
            source,
            self._pipeline.describe_retargeting(),
            self._pipeline.describe_filter(),
            self.settings.pace,
            f" ({self._timer.kind})"
            if self._timer is not None and self.settings.pace == "realtime"
            else "",
            f", waiting for {self.settings.wait_clients} clients"
            if self.settings.wait_clients
            else "",
        )
        return server

    def _tls_context(self) -> ssl.SSLContext | None:
        cert, key = self.settings.tls_cert, self.settings.tls_key
        if cert is None:
            return None
        context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
        context.minimum_version = ssl.TLSVersion.TLSv1_2
        try:
            context.load_cert_chain(cert, key)
        except (OSError, ssl.SSLError) as exc:
            reason = getattr(exc, "strerror", None) or getattr(exc, "reason", None) or exc
            raise ServerError(f"cannot load the TLS certificate {cert}: {reason}") from exc
        return context

    async def _produce(self) -> None:
        """The one producer loop: every source is an async iterator of items, a frame through
        the pipeline, a packet (a ROS 2 joint command) as it is."""
        await self._enough_clients.wait()
        source = self._source
        packets_of = self._pipeline.packets
        clock = time.monotonic_ns
        items = aiter(source) if isinstance(source, LiveSource) else self._replay(source)
        async with contextlib.aclosing(items):
            async for item in items:
                frame_ns = clock()
                if isinstance(item, SkeletonFrame):
                    self._send(packets_of(item), item, frame_ns)
                else:  # a ROS 2 joint command: a packet as it is
                    self._send((item,), None, frame_ns)

    async def _replay(self, source: Source) -> AsyncGenerator[SkeletonFrame, None]:
        """The frames of a recording, the synthetic operator or a camera, each when it is due
        (``--pace realtime``: at its recorded time, unless the source is live) and looped
        (``--loop-source``: the next pass starts a period after the last frame)."""
        realtime = self.settings.pace == "realtime"
        clock = time.monotonic_ns
        start_ns = clock()
        offset_ns = 0
        while True:
            first_t: float | None = None
            prev_t = last_t = 0.0
            # A live source (a camera) delivers its frames in real time: they are not paced.
            paced = realtime and not source.traits.live
            async with contextlib.aclosing(source_frames(source)) as frames:
                async for frame in frames:
                    t = frame.t_s
                    if first_t is None:
                        first_t = t
                    prev_t, last_t = last_t, t
                    if paced:
                        await self._sleep_until(start_ns + offset_ns + round((t - first_t) * 1e9))
                    else:
                        await asyncio.sleep(0)  # let the transports and the listener run
                    yield frame
            if not self.settings.loop_source or self._reopen is None or first_t is None:
                return
            if not source.traits.replayable:  # a camera that ended
                return
            period_s = last_t - prev_t if last_t > prev_t else 1.0 / self.settings.rate_hz
            offset_ns += round((last_t - first_t + period_s) * 1e9)
            source = self._reopen()

    def _send(
        self,
        packets: Sequence[tuple[Mode, tuple[float, ...]]],
        frame: SkeletonFrame | None,
        frame_ns: int,
    ) -> None:
        """The one send step of every source: each packet numbered, packed, offered to every
        client, and logged (the send log's frame and send times; the frame log's skeleton,
        when there is one, with the same send time)."""
        if not packets:
            self._without_values += 1
            return
        send_log, frame_log = self._send_log, self._frame_log
        for mode, values in packets:
            self._packets += 1
            data = pack(self._packets, values, mode)
            for client in self._fanout:
                client.offer(data)
            if send_log is not None or frame_log is not None:
                sent_ns = time.monotonic_ns()
                if send_log is not None:
                    send_log.record(self._packets, frame_ns, sent_ns)
                if frame_log is not None and frame is not None:
                    frame_log.record(self._packets, frame, sent_ns)

    async def _sleep_until(self, deadline_ns: int) -> None:
        """Wait for an absolute monotonic deadline; records how late the wake-up was."""
        if self._timer is not None:
            await self._timer.sleep_until(deadline_ns)
        else:
            while (remaining_ns := deadline_ns - time.monotonic_ns()) > 0:
                await asyncio.sleep(remaining_ns / 1e9)
        late_ns = time.monotonic_ns() - deadline_ns
        self._paced_frames += 1
        self._late_sum_ns += late_ns
        self._late_max_ns = max(self._late_max_ns, late_ns)

    async def _drain(self, timeout_s: float) -> None:
        """Wait until every client has taken its packets (bounded: a stuck client gets cut off)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while any(c.pending for c in self._fanout):
            if loop.time() >= deadline:
                logger.warning("clients still behind after %.1f s: closing anyway", timeout_s)
                return
            await asyncio.sleep(_POLL_S)

    async def _close_clients(self) -> None:
        clients = list(self._clients)
        for client in clients:
            client.close()
        if clients:
            lost = [c.lost for c in clients]
            _, pending = await asyncio.wait(lost, timeout=CLOSE_TIMEOUT_S)
            if pending:
                for client in clients:
                    client.close(abort=True)
                await asyncio.wait(lost, timeout=CLOSE_TIMEOUT_S)

    def summary(self) -> ServerSummary:
        frames = self._paced_frames
        return ServerSummary(
            packets=self._packets,
            frames_without_values=self._without_values,
            clients_served=self._served,
            connections_refused=self._refused,
            clients=tuple(self._history) + tuple(c.stats() for c in self._clients),
            paced_frames=frames,
            mean_late_us=self._late_sum_ns / frames / 1e3 if frames else 0.0,
            max_late_us=self._late_max_ns / 1e3,
        )


def _closed_by_peer(exc: Exception) -> bool:
    """A client that closed its end while the server was writing: its normal way to leave."""
    return isinstance(exc, BrokenPipeError | ConnectionResetError)


def _format_address(address: object) -> str:
    if isinstance(address, tuple):
        host = str(address[0])
        return f"[{host}]:{address[1]}" if ":" in host else f"{host}:{address[1]}"
    return str(address)
