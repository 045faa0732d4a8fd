"""The fuzz runner (fuzz/run_all.py): its discovery and its reading of libFuzzer's output.

A short real run of the packet-stream harness runs where atheris is installed (the fuzz extra);
fuzzing proper is `make fuzz`, outside the default test run.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
RUN_ALL = REPO_ROOT / "fuzz" / "run_all.py"

LIBFUZZER_LOG = """\
INFO: Instrumenting protocol.stream
INFO: Seed: 2235309261
#2\tINITED cov: 20 ft: 40 corp: 5/868b exec/s: 0 rss: 53Mb
#1024\tpulse  cov: 28 ft: 120 corp: 30/3000b lim: 1000 exec/s: 512 rss: 80Mb
#188120\tDONE   cov: 29 ft: 134 corp: 37/8786b lim: 1646 exec/s: 3083 rss: 97Mb
Done 188120 runs in 61 second(s)
stat::number_of_executed_units: 188120
stat::average_exec_per_sec:     3083
stat::new_units_added:          120
"""

CRASH_LOG = """\
#4\tINITED cov: 12 ft: 12 corp: 1/65b exec/s: 0 rss: 53Mb
 === Uncaught Python exception: ===
HarnessFailure: packet does not re-encode to its bytes
artifact_prefix='fuzz/corpus/crashes/x/'; Test unit written to fuzz/corpus/crashes/x/crash-2504
stat::number_of_executed_units: 4
"""


def load_run_all() -> ModuleType:
    spec = importlib.util.spec_from_file_location("fuzz_run_all", RUN_ALL)
    if spec is None or spec.loader is None:
        raise ImportError(RUN_ALL)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_every_fuzz_script_is_discovered_by_its_name() -> None:
    harnesses = load_run_all().discover()
    assert harnesses["packet_stream"] == REPO_ROOT / "fuzz" / "fuzz_packet_stream.py"
    assert "run_all" not in harnesses
    assert all(path.name.startswith("fuzz_") for path in harnesses.values())


def test_final_figures_are_read_from_the_libfuzzer_log() -> None:
    figures, artifacts = load_run_all().parse_output(LIBFUZZER_LOG)
    assert figures == {
        "executions": 188120,
        "exec_per_s": 3083,
        "coverage_edges": 29,
        "features": 134,
        "corpus_units": 37,
    }
    assert artifacts == ()


def test_a_crash_is_reported_with_its_input_file() -> None:
    figures, artifacts = load_run_all().parse_output(CRASH_LOG)
    assert artifacts == ("fuzz/corpus/crashes/x/crash-2504",)
    assert figures["executions"] == 4


def test_an_unknown_harness_is_a_usage_error() -> None:
    with pytest.raises(SystemExit) as excinfo:
        load_run_all().main(["--only", "no_such_harness"])
    assert excinfo.value.code == 2


def test_packet_stream_harness_runs_clean_for_a_few_hundred_inputs(tmp_path: Path) -> None:
    pytest.importorskip("atheris", reason="atheris is the fuzz extra: pip install -e '.[fuzz]'")
    completed = subprocess.run(
        [
            sys.executable,
            str(RUN_ALL),
            "--only",
            "packet_stream",
            "--runs",
            "300",
            "--seconds",
            "60",
            "--corpus-root",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
        cwd=REPO_ROOT,
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr
    row = next(line for line in completed.stdout.splitlines() if line.startswith("packet_stream"))
    assert row.split()[-1] == "ok"
    assert int(row.split()[2]) >= 300  # executions
    assert (tmp_path / "logs" / "packet_stream.log").is_file()
