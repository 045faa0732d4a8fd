"""The spoken-command dictionary (Basque and English), the "repeat" rule and the timed lines."""

from __future__ import annotations

from pathlib import Path

import pytest

from teleop_server.errors import SourceError
from teleop_server.nao.commands import (
    DICTIONARY,
    MIN_CONFIDENCE,
    SpokenLine,
    load_commands,
    match_command,
    parse_lines,
)
from teleop_server.nao.walk import Command


@pytest.mark.parametrize(
    ("text", "command"),
    [
        ("Altxatu", Command.STAND_UP),
        ("tente jarri", Command.STAND_UP),
        ("Zutik jarri!", Command.STAND_UP),
        ("please stand up", Command.STAND_UP),
        ("eseri", Command.SIT_DOWN),
        ("sit down now", Command.SIT_DOWN),
        ("aurrera joan", Command.FORWARD),
        ("move forward", Command.FORWARD),
        ("atzera", Command.BACKWARD),
        ("go back a little", Command.BACKWARD),
        ("ezkerrera", Command.LEFT),
        ("move left", Command.LEFT),
        ("eskuinera joan", Command.RIGHT),
        ("step right", Command.RIGHT),
        ("biratu ezkerrera", Command.TURN_LEFT),
        ("turn left", Command.TURN_LEFT),
        ("eskuinera biratu", Command.TURN_RIGHT),
        ("Turn RIGHT.", Command.TURN_RIGHT),
        ("gelditu", Command.STOP),
        ("stop", Command.STOP),
        ("NAO, mesedez, aurrera egin", Command.FORWARD),
    ],
)
def test_dictionary_maps_basque_and_english(text: str, command: Command) -> None:
    assert match_command(text) is command


def test_every_command_has_synonyms_in_both_languages() -> None:
    assert set(DICTIONARY) == set(Command)
    for command, phrases in DICTIONARY.items():
        assert len(phrases) >= 3, command


def test_the_longest_phrase_wins_turn_left_is_not_move_left() -> None:
    assert match_command("ezkerrera biratu") is Command.TURN_LEFT
    assert match_command("ezkerrera") is Command.LEFT


def test_words_match_whole_not_inside_other_words() -> None:
    assert match_command("outstanding") is None
    assert match_command("standing") is None


@pytest.mark.parametrize("text", ["kaixo", "dance for me", "", "move forward and then stop"])
def test_unknown_or_ambiguous_text_matches_nothing(text: str) -> None:
    assert match_command(text) is None


def test_below_the_confidence_threshold_the_answer_is_repeat() -> None:
    assert MIN_CONFIDENCE == 0.15
    assert SpokenLine(t_s=0.0, text="altxatu", confidence=0.149).command() is None
    assert SpokenLine(t_s=0.0, text="altxatu", confidence=0.15).command() is Command.STAND_UP
    assert SpokenLine(t_s=0.0, text="kaixo", confidence=0.9).command() is None


def test_timed_lines_parse_with_optional_confidence() -> None:
    lines = ["# a script", "", "1.0 altxatu", "2.5  aurrera joan @ 0.82", "3 stop@0.1"]
    got = list(parse_lines(lines, "x"))
    assert got == [
        SpokenLine(t_s=1.0, text="altxatu"),
        SpokenLine(t_s=2.5, text="aurrera joan", confidence=0.82),
        SpokenLine(t_s=3.0, text="stop", confidence=0.1),
    ]


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        ("soon altxatu", "starts with its time"),
        ("1.0", "needs the recognised text"),
        ("1.0 altxatu @ sure", "must be a number"),
        ("1.0 altxatu @ 1.5", "confidence must be in"),
        ("-1 altxatu", "time must be"),
        ("nan altxatu", "time must be"),
    ],
)
def test_a_bad_line_names_its_file_and_line(line: str, reason: str, tmp_path: Path) -> None:
    path = tmp_path / "c.txt"
    path.write_text(f"0.5 altxatu\n{line}\n", encoding="utf-8")
    with pytest.raises(SourceError, match=rf"c\.txt:2: .*{reason}"):
        load_commands(path)


def test_times_going_back_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "c.txt"
    path.write_text("2 altxatu\n1 eseri\n", encoding="utf-8")
    with pytest.raises(SourceError, match=r"c\.txt:2: time 1 s goes back from 2 s"):
        load_commands(path)


def test_a_missing_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match="cannot read the commands file"):
        load_commands(tmp_path / "missing.txt")
