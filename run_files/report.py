"""The run's JSON object files: the client's report (SPEC section 7, written by
`lpc.report.write_report`) and the demo's summary, read back."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from run_files.errors import FileFormatError

__all__ = ["read_report"]


def read_report(path: Path) -> dict[str, Any]:
    """A JSON object file of the run (the client's report, the summary); FileFormatError (one
    line) when it is missing or not an object."""
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FileFormatError(f"cannot read {path}: {exc}") from exc
    if not isinstance(report, dict):
        raise FileFormatError(f"{path}: not a JSON object")
    return report
