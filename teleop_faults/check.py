"""`teleop-faults --check REPORT.json`: a client's report against what the scenario sent.

The peer's summary says, under ``expected``, what the client must have counted, each count named
by where the client's report keeps it: a dotted path (``packets.stale``, ``link.connects``) or a
sum of them (``packets.applied + packets.superseded + packets.ignored``). `compare` reads each
one in the report and says, key by key, whether it is equal; a key the report lacks is a
mismatch too.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from teleop_faults.errors import CheckError

# How often a report that is still to be written is looked for.
REPORT_POLL_S = 0.05
_SUM = " + "


@dataclass(frozen=True, slots=True, kw_only=True)
class KeyCheck:
    """One count: what the peer sent for, what the report says (None: the report lacks it)."""

    key: str
    expected: int
    reported: int | None

    @property
    def ok(self) -> bool:
        return self.reported == self.expected

    def line(self) -> str:
        if self.reported is None:
            return f"{self.key}: expected {self.expected}, not in the report  MISMATCH"
        verdict = "ok" if self.ok else "MISMATCH"
        return f"{self.key}: expected {self.expected}, report {self.reported}  {verdict}"


def _lookup(report: Mapping[str, Any], path: str) -> int | None:
    node: Any = report
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, int):
        return None
    return node


def reported_value(report: Mapping[str, Any], key: str) -> int | None:
    """The report's count for `key` (a dotted path or a sum of them); None if any is missing."""
    total = 0
    for path in key.split(_SUM):
        value = _lookup(report, path.strip())
        if value is None:
            return None
        total += value
    return total


def compare(report: Mapping[str, Any], expected: Mapping[str, int]) -> list[KeyCheck]:
    """Every expected count against the report, in the summary's order."""
    return [
        KeyCheck(key=key, expected=int(value), reported=reported_value(report, key))
        for key, value in expected.items()
    ]


def load_json(path: Path, what: str) -> dict[str, Any]:
    """A JSON object from `path`; CheckError (one line, naming the file) if it cannot be read."""
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CheckError(f"cannot read the {what} {path}: {exc.strerror or exc}") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckError(f"the {what} {path} is not JSON: {exc}") from exc
    if not isinstance(document, dict):
        raise CheckError(f"the {what} {path} is not a JSON object")
    return document


def expected_of(summary: Mapping[str, Any], path: Path) -> dict[str, int]:
    """The ``expected`` counts of a peer summary; CheckError if it has none."""
    expected = summary.get("expected")
    if not isinstance(expected, dict) or not all(
        isinstance(v, int) and not isinstance(v, bool) for v in expected.values()
    ):
        raise CheckError(f"{path} is not a teleop-faults summary (no 'expected' counts)")
    return expected


def wait_for_report(
    path: Path,
    *,
    newer_than_s: float,
    timeout_s: float,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> None:
    """Wait until `path` was written after `newer_than_s` (wall-clock seconds, as file times are):
    the client writes its report once its run is over, after it closed the link. CheckError if
    it is not there within `timeout_s`."""
    deadline = clock() + timeout_s
    while True:
        try:
            if path.stat().st_mtime >= newer_than_s:
                return
        except OSError:
            pass
        if clock() >= deadline:
            raise CheckError(f"no report written to {path} within {timeout_s:g} s of the run")
        sleep(REPORT_POLL_S)
