"""Run every benchmark ``benchmarks/bench_*.py`` in turn, each printing its own figures.

A benchmark is a script with ``main(argv: Sequence[str] | None = None) -> int`` that accepts
``--quick``; a new one is picked up by its file name alone. Each runs in its own interpreter (a
fresh process: no warm caches, threads or scheduling settings carried over from the one before),
called through its ``main`` with the flags given here, its output passed straight through.

    python benchmarks/run_all.py [--quick] [--only NAME ...] [--list] [-- EXTRA ARGS]

NAME is the part after ``bench_`` (``protocol`` for ``bench_protocol.py``). Arguments after
``--`` go to every benchmark run. Exit status 1 when a benchmark failed, 0 otherwise. Figures
are printed, never asserted: timing on a shared machine is a measurement, not a test.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
REPO_ROOT = BENCH_DIR.parent
BENCH_PREFIX = "bench_"

# Loads a benchmark by path and exits with what its main(argv) returns.
_BOOTSTRAP = """\
import importlib.util, sys
path, argv = sys.argv[1], sys.argv[2:]
sys.path.insert(0, {root!r})
spec = importlib.util.spec_from_file_location("__benchmark__", path)
module = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = module
spec.loader.exec_module(module)
sys.exit(module.main(argv))
"""


@dataclass(frozen=True, slots=True, kw_only=True)
class BenchResult:
    name: str
    returncode: int
    elapsed_s: float


def discover() -> dict[str, Path]:
    """Benchmark name -> script, for every ``benchmarks/bench_*.py``, in name order."""
    return {
        path.stem.removeprefix(BENCH_PREFIX): path
        for path in sorted(BENCH_DIR.glob(f"{BENCH_PREFIX}*.py"))
    }


def run_benchmark(name: str, script: Path, argv: Sequence[str]) -> BenchResult:
    shown = script.relative_to(REPO_ROOT) if script.is_relative_to(REPO_ROOT) else script
    banner = f"== {name} ({' '.join([str(shown), *argv])}) "
    print(banner + "=" * max(0, 100 - len(banner)), flush=True)
    bootstrap = _BOOTSTRAP.format(root=str(REPO_ROOT))
    start = time.perf_counter()
    completed = subprocess.run(
        [sys.executable, "-c", bootstrap, str(script), *argv], cwd=REPO_ROOT, check=False
    )
    elapsed_s = time.perf_counter() - start
    print(flush=True)
    return BenchResult(name=name, returncode=completed.returncode, elapsed_s=elapsed_s)


def main(argv: Sequence[str] | None = None) -> int:
    args_in = list(sys.argv[1:] if argv is None else argv)
    extra: list[str] = []
    if "--" in args_in:
        split = args_in.index("--")
        args_in, extra = args_in[:split], args_in[split + 1 :]
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="passed to every benchmark")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="run only this benchmark (repeatable)"
    )
    parser.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    args = parser.parse_args(args_in)
    benchmarks = discover()
    if args.list:
        for name, script in benchmarks.items():
            print(f"{name}\t{script.relative_to(REPO_ROOT)}")
        return 0
    if args.only:
        wanted = [name.removeprefix(BENCH_PREFIX).removesuffix(".py") for name in args.only]
        unknown = sorted(set(wanted) - set(benchmarks))
        if unknown:
            parser.error(f"no benchmark {', '.join(unknown)}; have {', '.join(benchmarks)}")
        benchmarks = {name: benchmarks[name] for name in wanted}
    if not benchmarks:
        print("no benchmarks/bench_*.py found", file=sys.stderr)
        return 1
    bench_argv = (["--quick"] if args.quick else []) + extra
    results = [run_benchmark(name, script, bench_argv) for name, script in benchmarks.items()]
    print("== summary " + "=" * 89)
    for r in results:
        outcome = "ok" if r.returncode == 0 else f"FAILED (exit {r.returncode})"
        print(f"{r.name:<24} {r.elapsed_s:8.1f} s  {outcome}")
    return 1 if any(r.returncode != 0 for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
