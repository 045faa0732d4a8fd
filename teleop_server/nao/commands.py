"""The spoken-command layer of the paper (III.A.c), fed with recognised text instead of audio.

The paper's recogniser is a cloud service; what it hands on is text and a confidence, and that
is what this module takes. A hypothesis below `MIN_CONFIDENCE` is declined (paper: "lower than a
predefined threshold (0.15 for the performed experiments), the response is declined and treated as
an error message"); a declined or unmatched text gets the "repeat" answer.

Matching. The text is lower-cased, stripped of accents and punctuation and split into words; the
dictionary's phrases (several synonyms per command, Basque and English) are looked for as whole
word sequences anywhere in it ("it can be a long sentence"). The longest phrase found wins, so
"turn left" is a turn, not a step to the left. Two different commands in one utterance ("forward
and then stop") are ambiguous: repeat.

Timed lines (``--commands FILE``, ``-`` for standard input)::

    # seconds since the stream's first frame, the recognised text, optionally "@ confidence"
    1.0  altxatu
    4.5  aurrera joan @ 0.82
    9.0  please turn left

Blank lines and ``#`` comments are skipped. Times are finite, non-negative and non-decreasing; a
confidence is in [0, 1] (1 when omitted). A bad line in a file is a `SourceError` naming
``FILE:LINE`` before anything is streamed.
"""

from __future__ import annotations

import math
import re
import unicodedata
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from teleop_server.errors import SourceError
from teleop_server.nao.walk import Command

MIN_CONFIDENCE = 0.15
"""The paper's threshold: a hypothesis less confident than this is declined."""

REPEAT_ANSWER = "Ez dut ulertu, errepikatu mesedez. (I did not understand, please repeat.)"
"""What NAO says when it did not understand (the paper's robot answers in Basque)."""

DICTIONARY: dict[Command, tuple[str, ...]] = {
    Command.STAND_UP: (
        "altxatu", "tente jarri", "zutik jarri", "zutik",
        "stand up", "get up", "stand",
    ),
    Command.SIT_DOWN: (
        "eseri", "eseri zaitez", "makurtu", "kokorikatu",
        "sit down", "sit", "crouch", "crouch down",
    ),
    Command.FORWARD: (
        "aurrera", "aurrera joan", "aurrera egin", "aurrerantz",
        "move forward", "go forward", "walk forward", "forward", "forwards", "ahead",
    ),
    Command.BACKWARD: (
        "atzera", "atzera joan", "atzera egin", "atzerantz",
        "move backward", "go backward", "walk backward", "backward", "backwards", "go back",
    ),
    Command.LEFT: (
        "ezkerrera", "ezkerrera joan", "ezkerretara", "ezkerrerantz",
        "move left", "go left", "step left", "walk left",
    ),
    Command.RIGHT: (
        "eskuinera", "eskuinera joan", "eskuinetara", "eskuinerantz",
        "move right", "go right", "step right", "walk right",
    ),
    Command.TURN_LEFT: (
        "ezkerrera biratu", "biratu ezkerrera", "ezkerrera jiratu", "jiratu ezkerrera",
        "turn left", "rotate left",
    ),
    Command.TURN_RIGHT: (
        "eskuinera biratu", "biratu eskuinera", "eskuinera jiratu", "jiratu eskuinera",
        "turn right", "rotate right",
    ),
    Command.STOP: (
        "gelditu", "geldi", "gelditu zaitez", "nahikoa",
        "stop", "halt", "stay",
    ),
}  # fmt: skip
"""Several synonyms per command, Basque first (the paper's language), then English."""

_WORD = re.compile(r"[a-z0-9]+")


def words_of(text: str) -> tuple[str, ...]:
    """Lower-case words without accents or punctuation ("¡Altxatu!" -> ("altxatu",))."""
    folded = unicodedata.normalize("NFKD", text.casefold())
    plain = "".join(c for c in folded if not unicodedata.combining(c))
    return tuple(_WORD.findall(plain))


_PHRASES: tuple[tuple[tuple[str, ...], Command], ...] = tuple(
    sorted(
        (
            (words_of(phrase), command)
            for command, phrases in DICTIONARY.items()
            for phrase in phrases
        ),
        key=lambda item: -len(item[0]),
    )
)


def match_command(text: str) -> Command | None:
    """The command `text` asks for; None when it asks for none or for two different ones."""
    words = words_of(text)
    taken = [False] * len(words)
    found: set[Command] = set()
    for phrase, command in _PHRASES:  # longest phrases first
        n = len(phrase)
        for start in range(len(words) - n + 1):
            if words[start : start + n] == phrase and not any(taken[start : start + n]):
                taken[start : start + n] = [True] * n
                found.add(command)
    return found.pop() if len(found) == 1 else None


@dataclass(frozen=True, slots=True, kw_only=True)
class SpokenLine:
    """One recognised utterance: when (seconds since the stream's first frame), what, how sure."""

    t_s: float
    text: str
    confidence: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0.0):
            raise ValueError(f"time must be a finite number of seconds >= 0, got {self.t_s}")
        if not (math.isfinite(self.confidence) and 0.0 <= self.confidence <= 1.0):
            raise ValueError(f"confidence must be in [0, 1], got {self.confidence}")

    def command(self) -> Command | None:
        """What NAO does: a command, or None for the "repeat" answer (unsure or not understood)."""
        if self.confidence < MIN_CONFIDENCE:
            return None
        return match_command(self.text)


def parse_line(line: str) -> SpokenLine | None:
    """One timed line; None for a blank or comment line; ValueError (one line) when bad."""
    body = line.strip()
    if not body or body.startswith("#"):
        return None
    head, _, rest = body.partition(" ")
    try:
        t_s = float(head)
    except ValueError:
        raise ValueError(f"a line starts with its time in seconds, got {head!r}") from None
    text, at, conf = rest.rpartition("@")
    if not at:
        text, confidence = rest, 1.0
    else:
        try:
            confidence = float(conf)
        except ValueError:
            raise ValueError(
                f"confidence after '@' must be a number, got {conf.strip()!r}"
            ) from None
    text = text.strip()
    if not text:
        raise ValueError("a line needs the recognised text after its time")
    return SpokenLine(t_s=t_s, text=text, confidence=confidence)


def parse_lines(lines: Iterable[str], name: str) -> Iterator[SpokenLine]:
    """The timed lines of `lines`; a bad one raises SourceError ``name:LINE: what is wrong``."""
    last_t = 0.0
    for number, line in enumerate(lines, start=1):
        try:
            spoken = parse_line(line)
            if spoken is not None and spoken.t_s < last_t:
                raise ValueError(f"time {spoken.t_s:g} s goes back from {last_t:g} s")
        except ValueError as exc:
            raise SourceError(f"{name}:{number}: {exc}") from exc
        if spoken is not None:
            last_t = spoken.t_s
            yield spoken


def load_commands(path: Path) -> tuple[SpokenLine, ...]:
    """Every timed line of a commands file, checked before the stream starts."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise SourceError(f"{path}: cannot read the commands file: {reason}") from exc
    return tuple(parse_lines(text.splitlines(), str(path)))
