"""The benchmark scripts run and print their figures (never checked: timing is not a test)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
BENCH_DIR = REPO_ROOT / "benchmarks"


def load(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"bench_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ImportError(path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_protocol_benchmark_prints_every_operation(capsys: pytest.CaptureFixture[str]) -> None:
    bench = load(BENCH_DIR / "bench_protocol.py")
    assert bench.main(["--packets", "20", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    for operation in (
        "struct.pack",
        "encode",
        "struct.unpack",
        "decode",
        "stream, 4096 B feeds",
        "stream, one packet per feed",
        "pack (unvalidated)",
        "unpack + Packet, no checks",
        "bulk decode_many",
        "vs struct.unpack",
    ):
        assert operation in out


def test_run_all_lists_every_benchmark_script(capsys: pytest.CaptureFixture[str]) -> None:
    run_all = load(BENCH_DIR / "run_all.py")
    assert run_all.main(["--list"]) == 0
    listed = dict(line.split("\t") for line in capsys.readouterr().out.splitlines())
    assert listed["protocol"] == "benchmarks/bench_protocol.py"
    assert set(listed) == {p.stem.removeprefix("bench_") for p in BENCH_DIR.glob("bench_*.py")}


def test_run_all_passes_flags_through_to_main_and_reports_ok() -> None:
    completed = subprocess.run(
        [
            *(sys.executable, str(BENCH_DIR / "run_all.py"), "--only", "protocol", "--quick"),
            *("--", "--packets", "20", "--repeats", "1"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert completed.returncode == 0, completed.stderr
    assert "20 packets per batch" in completed.stdout
    assert "--quick --packets 20 --repeats 1" in completed.stdout
    assert completed.stdout.rstrip().splitlines()[-1].split()[-1] == "ok"


def test_a_failing_benchmark_is_reported_with_its_exit_status(tmp_path: Path) -> None:
    run_all = load(BENCH_DIR / "run_all.py")
    script = tmp_path / "bench_broken.py"
    script.write_text("def main(argv=None):\n    return 3\n")
    result = run_all.run_benchmark("broken", script, [])
    assert result.returncode == 3


def test_run_all_refuses_an_unknown_benchmark() -> None:
    run_all = load(BENCH_DIR / "run_all.py")
    with pytest.raises(SystemExit) as excinfo:
        run_all.main(["--only", "no_such_bench"])
    assert excinfo.value.code == 2
