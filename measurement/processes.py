"""Starting and stopping the server and the client as two real processes, cleanly.

Each process runs in its own session (so a signal to the demo's terminal does not reach it
twice), with stdout and stderr in log files. The server listens on port 0 (any free port, no
race between choosing a port and binding it) and the port is read from its "listening on" log
line. `stop()` ends a process by a signal and waits; `kill()` is the last resort at cleanup.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

from measurement.errors import DemoError

__all__ = [
    "ManagedProcess",
    "console_script",
    "find_console_script",
    "free_port",
    "stop_process_group",
    "tail",
    "wait_for_listener",
]

# The server's log line once it is bound: "listening on 127.0.0.1:40123 (loop ...".
_LISTENING = re.compile(r"listening on (?:\[[^\]]*\]|[^\s:,]+):(\d+)")
POLL_S = 0.02
"""How often a log file or an exit is polled while waiting (a negligible load)."""
TAIL_LINES = 15
"""Lines of a failing process's stderr shown in an error message."""


def find_console_script(name: str) -> list[str] | None:
    """The command that runs one of this project's console scripts: the one beside the running
    interpreter (the virtual environment's), else the one on PATH; None when neither exists.
    The one place that looks them up (the tools, the benchmarks and the tests)."""
    beside = Path(sys.executable).parent / name
    if beside.exists():
        return [str(beside)]
    found = shutil.which(name)
    return None if found is None else [found]


def console_script(name: str) -> list[str]:
    """`find_console_script`, or DemoError naming the script when it is not installed."""
    command = find_console_script(name)
    if command is None:
        raise DemoError(f"{name} is not installed (pip install -e . in the project)")
    return command


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now (for a peer that cannot be
    started on port 0 and report the port it got)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def wait_for_listener(port: int, process: subprocess.Popen[bytes] | None, timeout_s: float) -> bool:
    """True once something accepts on 127.0.0.1:`port`; False when `process` exits first or
    `timeout_s` passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if process is not None and process.poll() is not None:
            return False
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.settimeout(0.5)
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return True
        time.sleep(POLL_S)
    return False


def tail(path: Path, lines: int = TAIL_LINES) -> str:
    """The last lines of a log file ('' if it cannot be read)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-lines:])


def stop_process_group(process: subprocess.Popen[bytes], timeout_s: float = 5.0) -> None:
    """SIGTERM to the session of a process started with ``start_new_session``, SIGKILL if it
    has not gone after `timeout_s`; then reaped."""
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=timeout_s)


class ManagedProcess:
    """One console script as a child process, its stdout and stderr in files; a context manager
    that kills it (and its session) if it is still running on the way out."""

    def __init__(
        self, name: str, command: Sequence[str], *, stdout_path: Path, stderr_path: Path
    ) -> None:
        self.name = name
        self.command = list(command)
        self.stdout_path = stdout_path
        self.stderr_path = stderr_path
        with stdout_path.open("wb") as out, stderr_path.open("wb") as err:
            try:
                self.process = subprocess.Popen(
                    self.command, stdout=out, stderr=err, start_new_session=True
                )
            except OSError as exc:
                raise DemoError(f"cannot start {name}: {exc.strerror or exc}") from exc

    @property
    def returncode(self) -> int | None:
        return self.process.poll()

    def failure(self, what: str) -> DemoError:
        """An error that says what went wrong and shows the tail of the process's stderr."""
        code = self.process.poll()
        status = f" (exit code {code})" if code is not None else ""
        text = tail(self.stderr_path)
        detail = f"\n--- {self.name} stderr (last lines) ---\n{text}" if text else ""
        return DemoError(f"{self.name} {what}{status}{detail}")

    def wait_for_port(self, timeout_s: float) -> int:
        """The port from a "listening on HOST:PORT" line of the stderr log; DemoError if the
        process exits or the line does not come within `timeout_s`."""
        deadline = time.monotonic() + timeout_s
        while True:
            match = _LISTENING.search(tail(self.stderr_path, lines=50))
            if match is not None:
                return int(match.group(1))
            if self.process.poll() is not None:
                raise self.failure("exited before listening")
            if time.monotonic() > deadline:
                raise self.failure(f"did not listen within {timeout_s:g} s")
            time.sleep(POLL_S)

    def wait(self, timeout_s: float) -> int | None:
        """The exit code, or None if still running after `timeout_s`."""
        try:
            return self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, sig: signal.Signals, timeout_s: float) -> int | None:
        """Send `sig` and wait up to `timeout_s`; the exit code, or None if it did not exit."""
        if self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                self.process.send_signal(sig)
        return self.wait(timeout_s)

    def kill(self) -> None:
        """SIGKILL to the process's whole session, then reap it."""
        if self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.process.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(timeout=5.0)

    def __enter__(self) -> ManagedProcess:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.kill()
