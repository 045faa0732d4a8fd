"""Background load for a measurement under stress: a CPU hog on every CPU but the measured one
and a loopback UDP flood, each a process of its own, stopped on the way out."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from collections.abc import Iterator

from measurement.processes import stop_process_group

_HOG = "import os, sys\nos.sched_setaffinity(0, {int(sys.argv[1])})\nwhile True:\n    pass\n"
_FLOOD = """
import socket, threading
rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); rx.bind(("127.0.0.1", 0))
tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); address = rx.getsockname()
def receive():
    buffer = bytearray(65536)
    while True:
        rx.recv_into(buffer)
threading.Thread(target=receive, daemon=True).start()
payload = bytes(1400)
while True:
    try:
        tx.sendto(payload, address)
    except OSError:
        pass
"""


@contextlib.contextmanager
def background_load(avoid_cpu: int) -> Iterator[list[subprocess.Popen[bytes]]]:
    """A CPU hog on every CPU but `avoid_cpu` (on it if there is no other) and a loopback UDP
    flood; both are processes of their own, stopped on exit."""
    cpus = sorted(os.sched_getaffinity(0))
    others = [c for c in cpus if c != avoid_cpu] or cpus
    processes = [
        subprocess.Popen([sys.executable, "-c", _HOG, str(c)], start_new_session=True)
        for c in others
    ]
    processes.append(subprocess.Popen([sys.executable, "-c", _FLOOD], start_new_session=True))
    try:
        yield processes
    finally:
        for process in processes:
            stop_process_group(process)


@contextlib.contextmanager
def maybe_load(enabled: bool, rt_cpu: int) -> Iterator[None]:
    if not enabled:
        yield
        return
    with background_load(rt_cpu):
        yield
