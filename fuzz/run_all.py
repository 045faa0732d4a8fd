"""Run every fuzz harness ``fuzz/fuzz_*.py`` for a fixed time and print what each achieved.

Each harness is a standalone atheris script (``atheris.Setup(sys.argv, ...)``, ``atheris.Fuzz()``)
that takes libFuzzer flags; a new harness is picked up by its file name alone. For harness NAME
(``fuzz_NAME.py``) the runner uses:

- ``fuzz/corpus/NAME/``: the growing corpus, kept between runs (git-ignored);
- ``fuzz/seeds/NAME/``: committed seed inputs, read only, when the folder exists;
- ``fuzz/corpus/crashes/NAME/``: where libFuzzer writes an input that failed;
- ``fuzz/corpus/logs/NAME.log``: the full libFuzzer output.

Usage: ``python fuzz/run_all.py --seconds 60 [--only NAME ...] [--runs N] [--corpus-root DIR]``.
Exit status 1 when a harness found a failure (or could not run), 0 otherwise.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

FUZZ_DIR = Path(__file__).resolve().parent
CORPUS_ROOT = FUZZ_DIR / "corpus"
SEEDS_ROOT = FUZZ_DIR / "seeds"
HARNESS_PREFIX = "fuzz_"
# Inputs slower than this are findings too (a hang in a parser); libFuzzer's default is 1200 s.
PER_INPUT_TIMEOUT_S = 10
# A harness that allocates without bound is a finding; well above what the parsers need.
RSS_LIMIT_MB = 2048
# Start-up (imports, instrumentation, loading the corpus) on top of the fuzzing time.
STARTUP_ALLOWANCE_S = 120

# libFuzzer status lines: "#123456 DONE   cov: 321 ft: 654 corp: 40/2123b lim: 4096 exec/s: 8000"
_STATUS = re.compile(
    r"^#(?P<execs>\d+)\s+\w+\s+cov: (?P<cov>\d+) ft: (?P<ft>\d+) corp: (?P<corp>\d+)/"
)
_STAT = re.compile(r"^stat::(?P<key>\w+):\s+(?P<value>\d+)")
_ARTIFACT = re.compile(r"Test unit written to (?P<path>\S+)")


@dataclass(frozen=True, slots=True, kw_only=True)
class HarnessResult:
    name: str
    returncode: int
    executions: int
    exec_per_s: int
    coverage_edges: int
    features: int
    corpus_units: int
    artifacts: tuple[str, ...]
    log_path: Path

    @property
    def failed(self) -> bool:
        return self.returncode != 0 or bool(self.artifacts)


def discover() -> dict[str, Path]:
    """Harness name -> script, for every ``fuzz/fuzz_*.py``."""
    return {
        path.stem.removeprefix(HARNESS_PREFIX): path
        for path in sorted(FUZZ_DIR.glob(f"{HARNESS_PREFIX}*.py"))
    }


def parse_output(text: str) -> tuple[dict[str, int], tuple[str, ...]]:
    """The figures of one libFuzzer run (last status line, final stats) and any failing inputs."""
    figures = dict.fromkeys(
        ("executions", "exec_per_s", "coverage_edges", "features", "corpus_units"), 0
    )
    artifacts: list[str] = []
    for line in text.splitlines():
        if status := _STATUS.match(line):
            figures["executions"] = int(status["execs"])
            figures["coverage_edges"] = int(status["cov"])
            figures["features"] = int(status["ft"])
            figures["corpus_units"] = int(status["corp"])
        elif stat := _STAT.match(line):
            if stat["key"] == "number_of_executed_units":
                figures["executions"] = int(stat["value"])
            elif stat["key"] == "average_exec_per_sec":
                figures["exec_per_s"] = int(stat["value"])
        elif artifact := _ARTIFACT.search(line):
            artifacts.append(artifact["path"])
    return figures, tuple(artifacts)


def run_harness(
    name: str, script: Path, *, seconds: int, runs: int | None, corpus_root: Path = CORPUS_ROOT
) -> HarnessResult:
    corpus = corpus_root / name
    crashes = corpus_root / "crashes" / name
    log_path = corpus_root / "logs" / f"{name}.log"
    for folder in (corpus, crashes, log_path.parent):
        folder.mkdir(parents=True, exist_ok=True)
    command = [
        sys.executable,
        str(script),
        f"-max_total_time={seconds}",
        f"-timeout={PER_INPUT_TIMEOUT_S}",
        f"-rss_limit_mb={RSS_LIMIT_MB}",
        f"-artifact_prefix={crashes}/",
        "-print_final_stats=1",
    ]
    if runs is not None:
        command.append(f"-runs={runs}")
    command.append(str(corpus))
    seeds = SEEDS_ROOT / name
    if seeds.is_dir():
        command.append(str(seeds))
    print(f"[{name}] {' '.join(command[1:])}", flush=True)
    try:
        completed = subprocess.run(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
            timeout=seconds + STARTUP_ALLOWANCE_S,
            check=False,
            cwd=FUZZ_DIR.parent,
        )
        output, returncode = completed.stdout, completed.returncode
    except subprocess.TimeoutExpired as exc:
        raw = exc.stdout or ""
        output = raw if isinstance(raw, str) else raw.decode(errors="replace")
        output += f"\nrun_all: killed after {seconds + STARTUP_ALLOWANCE_S} s\n"
        returncode = -1
    log_path.write_text(output)
    figures, artifacts = parse_output(output)
    return HarnessResult(
        name=name, returncode=returncode, artifacts=artifacts, log_path=log_path, **figures
    )


def print_table(results: Sequence[HarnessResult], seconds: int) -> None:
    header = (
        f"{'harness':<24} {'seconds':>7} {'executions':>11} {'exec/s':>8} "
        f"{'cov':>6} {'ft':>7} {'corpus':>7}  result"
    )
    print()
    print(header)
    print("-" * len(header))
    for r in results:
        outcome = "ok" if not r.failed else f"FAILED (exit {r.returncode}, log {r.log_path})"
        print(
            f"{r.name:<24} {seconds:>7} {r.executions:>11} {r.exec_per_s:>8} "
            f"{r.coverage_edges:>6} {r.features:>7} {r.corpus_units:>7}  {outcome}"
        )
        for artifact in r.artifacts:
            print(f"    failing input: {artifact}")
    print("cov: instrumented code edges reached; ft: libFuzzer features (edges x hit counts)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=int, default=60, help="fuzzing time per harness")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="run only this harness (repeatable)"
    )
    parser.add_argument("--runs", type=int, help="stop each harness after this many inputs")
    parser.add_argument(
        "--corpus-root",
        type=Path,
        default=CORPUS_ROOT,
        metavar="DIR",
        help="corpus, crashes and logs under DIR (default fuzz/corpus)",
    )
    parser.add_argument("--list", action="store_true", help="list the harnesses and exit")
    args = parser.parse_args(argv)
    harnesses = discover()
    if args.list:
        for name, script in harnesses.items():
            print(f"{name}\t{script.relative_to(FUZZ_DIR.parent)}")
        return 0
    if args.only:
        unknown = sorted(set(args.only) - set(harnesses))
        if unknown:
            parser.error(f"no harness {', '.join(unknown)}; have {', '.join(harnesses)}")
        harnesses = {name: harnesses[name] for name in args.only}
    if not harnesses:
        print("no fuzz/fuzz_*.py harness found", file=sys.stderr)
        return 1
    try:
        import atheris  # noqa: F401
    except ImportError:
        print("atheris is not installed: .venv/bin/pip install -e '.[fuzz]'", file=sys.stderr)
        return 1
    results = [
        run_harness(
            name,
            script,
            seconds=args.seconds,
            runs=args.runs,
            corpus_root=args.corpus_root.resolve(),
        )
        for name, script in harnesses.items()
    ]
    print_table(results, args.seconds)
    return 1 if any(r.failed for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
