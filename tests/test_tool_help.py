"""Every tool of ``[project.scripts]``: ``--help`` exits 0 and opens with a complete sentence.

Each tool's ``main(["--help"])`` is called in-process (as a test of a CLI calls it); the
description is the paragraph argparse prints after the usage.
"""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
import tomllib
from collections.abc import Callable, Sequence

import pytest

from tests.conftest import REPO_ROOT

SCRIPTS: dict[str, str] = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text("utf-8"))[
    "project"
]["scripts"]
# A sentence: a capital first, at least four words, up to a full stop that ends a word.
SENTENCE = re.compile(r"[A-Z][^.!?]*?(?:\s+\S+){3,}?[^.!?]*[.!?](?=\s|$)")


def description(help_text: str) -> str:
    """The paragraph after the usage lines (they run up to the first blank line)."""
    paragraphs = re.split(r"\n\s*\n", help_text.strip())
    assert paragraphs[0].startswith("usage:"), help_text[:200]
    assert len(paragraphs) > 1, f"no description after the usage:\n{help_text[:400]}"
    return " ".join(paragraphs[1].split())


def opens_with_a_sentence(text: str) -> bool:
    """A capital first, four words or more up to a full stop, no markup, and the paragraph does
    not stop mid-sentence."""
    first = SENTENCE.match(text)
    return first is not None and "`" not in first.group(0) and text.endswith(".")


@pytest.mark.parametrize(
    ("text", "sentence"),
    [
        ("``c5g-jitter``: the jitter of the ways to run a loop, one after the other on", False),
        ("Measure the jitter of the ways to run a loop, one after the other on", False),
        ("the deadline jitter of the ways to run a loop.", False),
        ("Jitter of loops.", False),
        ("Render a run folder to an MP4 or GIF video.", True),
        ("Stream a skeleton as packets (the ROS-PC). Every flag is a key of the file.", True),
    ],
)
def test_what_counts_as_opening_with_a_sentence(text: str, sentence: bool) -> None:
    assert opens_with_a_sentence(text) is sentence


def tool_main(tool: str) -> Callable[[Sequence[str] | None], int]:
    module_name, _, function = SCRIPTS[tool].partition(":")
    main: Callable[[Sequence[str] | None], int] = getattr(
        importlib.import_module(module_name), function
    )
    return main


@pytest.mark.parametrize("tool", sorted(SCRIPTS))
def test_help_opens_with_a_complete_sentence(tool: str, capsys: pytest.CaptureFixture[str]) -> None:
    try:
        status = tool_main(tool)(["--help"])
    except SystemExit as exc:  # the next test's concern; here the text
        status = exc.code if isinstance(exc.code, int) else 0
    assert status == 0
    text = description(capsys.readouterr().out)
    assert opens_with_a_sentence(text), f"{tool} --help does not open with a sentence: {text!r}"


@pytest.mark.parametrize("tool", sorted(SCRIPTS))
def test_help_returns_0_rather_than_exiting(tool: str, capsys: pytest.CaptureFixture[str]) -> None:
    """``main(argv) -> int``: ``--help`` is a return, never a SystemExit from library code."""
    assert tool_main(tool)(["--help"]) == 0


BENCHMARKS = sorted(
    path.name
    for path in (REPO_ROOT / "benchmarks").glob("*.py")
    if "__main__" in path.read_text("utf-8")
)


@pytest.mark.parametrize("script", BENCHMARKS)
def test_a_benchmark_s_help_does_not_stop_mid_sentence(script: str) -> None:
    """``python benchmarks/NAME.py --help`` prints its docstring's first paragraph whole."""
    done = subprocess.run(
        [sys.executable, str(REPO_ROOT / "benchmarks" / script), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        cwd=REPO_ROOT,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    text = description(done.stdout)
    assert text.endswith((".", ".)")), f"{script} --help stops mid-sentence: {text!r}"
