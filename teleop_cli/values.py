"""Flag values checked by the parser itself, for the tools whose flags are not a configuration
model: ``type=number(gt=0)`` takes the text as a finite number within its bounds and refuses
anything else (``inf``, ``nan``, a negative value) in the words a model's flags use
(``--duration: must be a finite number > 0, got inf``); and `host_and_port`, a ``HOST:PORT``
value any configuration validates the same way."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def bounds_phrase(
    *,
    integer: bool,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> str:
    """What a number within these bounds is, in words: ``a finite number > 0``, ``an integer
    from 1 to 99``."""
    what = "an integer" if integer else "a finite number"
    low = f"> {gt:g}" if gt is not None else (f">= {ge:g}" if ge is not None else None)
    high = f"< {lt:g}" if lt is not None else (f"<= {le:g}" if le is not None else None)
    if ge is not None and le is not None and gt is None and lt is None:
        return f"{what} from {ge:g} to {le:g}"
    bounds = [bound for bound in (low, high) if bound is not None]
    return f"{what} {' and '.join(bounds)}" if bounds else what


def number(
    *,
    integer: bool = False,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> Callable[[str], float]:
    """An argparse ``type``: a finite float (or an int with ``integer``) within the bounds."""
    phrase = bounds_phrase(integer=integer, gt=gt, ge=ge, lt=lt, le=le)

    def parse(text: str) -> float:
        try:
            value = float(int(text)) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {phrase}, got {text!r}") from None
        inside = (
            math.isfinite(value)
            and (gt is None or value > gt)
            and (ge is None or value >= ge)
            and (lt is None or value < lt)
            and (le is None or value <= le)
        )
        if not inside:
            raise argparse.ArgumentTypeError(f"must be {phrase}, got {text}")
        return int(value) if integer else value

    parse.__name__ = "integer" if integer else "number"
    return parse


def host_and_port(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (``[v6]:PORT`` for IPv6, a port from 1 to 65535) as its two parts; a
    ValueError in a model's words (``must be HOST:PORT, got 'x'``) otherwise: a configuration
    field's validator names the flag or key."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"must be HOST:PORT, got {text!r}")
    return host, int(port)
