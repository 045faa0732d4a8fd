"""How a client run ended, for its exit status, its one stderr line and its report's note.

==== ======================= ====================================================================
exit outcome                 when
==== ======================= ====================================================================
0    ``ok``                  the link was up at the end and no fault was raised
1    ``fault``               a fault was raised (the C5G timeout after N missed cycles): the run
                             ended once the robot stood; a real C5G needs a reset now
2    (usage)                 a bad flag, configuration file, report path, profile: nothing ran
3    ``never_connected``     no connect to the server succeeded in the whole run
4    ``link_lost``           the link was up, was lost, and was not back at the end of the run
5    ``failed``              the run stopped on an internal error (the report is still written)
==== ======================= ====================================================================

One outcome per run, the first that applies in the order failed, fault, never_connected,
link_lost, ok. The stderr line is printed for every outcome but ``ok``; the note goes into the
report's ``notes`` for every outcome, ``ok`` included.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from lpc.report import Fault
from teleop_cli.errors import EXIT_USAGE

__all__ = [
    "EXIT_FAILED",
    "EXIT_FAULT",
    "EXIT_LINK_LOST",
    "EXIT_NEVER_CONNECTED",
    "EXIT_OK",
    "EXIT_STATUS",
    "EXIT_USAGE",
    "Outcome",
    "RunEnding",
    "Verdict",
    "classify",
]


class Outcome(enum.StrEnum):
    OK = "ok"
    FAULT = "fault"
    NEVER_CONNECTED = "never_connected"
    LINK_LOST = "link_lost"
    FAILED = "failed"


EXIT_OK = 0
EXIT_FAULT = 1
# 2 is EXIT_USAGE, every tool's: a bad flag or configuration, nothing ran.
EXIT_NEVER_CONNECTED = 3
EXIT_LINK_LOST = 4
EXIT_FAILED = 5

EXIT_STATUS = {
    Outcome.OK: EXIT_OK,
    Outcome.FAULT: EXIT_FAULT,
    Outcome.NEVER_CONNECTED: EXIT_NEVER_CONNECTED,
    Outcome.LINK_LOST: EXIT_LINK_LOST,
    Outcome.FAILED: EXIT_FAILED,
}


@dataclass(frozen=True, slots=True, kw_only=True)
class RunEnding:
    """What the outcome is decided from, taken when the loop returned (before the link closes)."""

    server: str
    """``host:port`` as given."""
    connects: int
    connect_failures: int
    link_up_at_end: bool
    last_drop: str
    """Why the last connection ended or the last attempt failed (the link's `DropReason`)."""
    last_loss_t_s: float | None
    """When the link was last lost, in seconds of the run (None: never)."""
    run_s: float
    faults: tuple[Fault, ...]
    crashed: bool = False

    def __post_init__(self) -> None:
        if self.connects < 0 or self.connect_failures < 0:
            raise ValueError("connects and connect_failures cannot be negative")


@dataclass(frozen=True, slots=True, kw_only=True)
class Verdict:
    outcome: Outcome
    exit_status: int
    message: str
    """One line, without the program's name: the stderr line and the report's note."""


def classify(ending: RunEnding) -> Verdict:
    """The run's outcome, exit status and the sentence that says it."""
    attempts = ending.connects + ending.connect_failures
    if ending.crashed:
        outcome = Outcome.FAILED
        detail = ending.faults[-1].detail if ending.faults else "internal error"
        message = f"the run stopped on an internal error: {detail}"
    elif ending.faults:
        outcome = Outcome.FAULT
        fault = ending.faults[0]
        message = (
            f"fault {fault.kind} at {fault.t_s:.3f} s (tick {fault.tick}): {fault.detail}; "
            "the run ended once the robot stood"
        )
    elif ending.connects == 0:
        outcome = Outcome.NEVER_CONNECTED
        last = f", last: {ending.last_drop}" if ending.last_drop != "none" else ""
        message = (
            f"never connected to {ending.server}: {ending.connect_failures} "
            f"{'attempt' if ending.connect_failures == 1 else 'attempts'} failed in "
            f"{ending.run_s:.1f} s{last}"
        )
    elif not ending.link_up_at_end:
        outcome = Outcome.LINK_LOST
        when = f" at {ending.last_loss_t_s:.3f} s" if ending.last_loss_t_s is not None else ""
        message = (
            f"the link to {ending.server} was lost{when} and was not back at the end of the run "
            f"({ending.connects} of {attempts} connect attempts succeeded, last: "
            f"{ending.last_drop})"
        )
    else:
        outcome = Outcome.OK
        message = f"the link to {ending.server} was up at the end and no fault was raised"
    status = EXIT_STATUS[outcome]
    return Verdict(outcome=outcome, exit_status=status, message=f"{message} (exit {status})")
