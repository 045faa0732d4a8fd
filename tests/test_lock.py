"""uv.lock against pyproject.toml, and the install that comes from it.

`make lock-check` (the first step of `make test`) runs here on copies of pyproject.toml, uv.lock
and the Makefile in a temporary folder, with the Makefile's uv and no network (`UV_OFFLINE`): uv
decides from the two files alone whether the lock still satisfies pyproject.toml. A lock that does
is used as it is; one that does not is re-resolved, which offline fails (or, when uv's cache holds
the index pages, ends in uv's own "needs to be updated"). Either way the target fails, saying so.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomli_w

REPO_ROOT = Path(__file__).resolve().parent.parent
UV = REPO_ROOT / ".uv" / "bin" / "uv"
MISMATCH = "make lock-check: uv.lock does not match pyproject.toml"
# Neither is in uv.lock: each, added to pyproject.toml, is a dependency the lock has not resolved.
UNLOCKED = "toolz>=0.12"
UNLOCKED_TOOL = "pytest-timeout>=2.3"


@pytest.fixture
def uv() -> Path:
    if not UV.exists():
        if os.environ.get("CI"):
            pytest.fail("CI is set and .uv/bin/uv is missing (`make test` installs it first)")
        pytest.skip("no .uv/bin/uv: `make lock-check` (the first step of `make test`) installs it")
    return UV


def pyproject() -> dict[str, Any]:
    return tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())


def project_copy(folder: Path, data: dict[str, Any] | None = None) -> Path:
    """pyproject.toml (or `data` written as TOML), uv.lock, the Makefile and a link to .uv."""
    if data is None:
        shutil.copy(REPO_ROOT / "pyproject.toml", folder / "pyproject.toml")
    else:
        (folder / "pyproject.toml").write_text(tomli_w.dumps(data))
    shutil.copy(REPO_ROOT / "uv.lock", folder / "uv.lock")
    shutil.copy(REPO_ROOT / "Makefile", folder / "Makefile")
    (folder / ".uv").symlink_to(REPO_ROOT / ".uv", target_is_directory=True)
    return folder


def lock_check(folder: Path) -> subprocess.CompletedProcess[str]:
    environment = {**os.environ, "UV_OFFLINE": "1", "UV_PYTHON_DOWNLOADS": "never"}
    environment.pop("MAKEFLAGS", None)
    return subprocess.run(
        ["make", "--no-print-directory", "lock-check"],
        cwd=folder,
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_lock_matches_pyproject_offline(uv: Path, tmp_path: Path) -> None:
    result = lock_check(project_copy(tmp_path))
    assert result.returncode == 0, result.stderr
    assert MISMATCH not in result.stderr


def test_the_unlocked_dependencies_of_this_test_are_not_in_the_lock() -> None:
    locked = set(re.findall(r'^name = "([^"]+)"$', (REPO_ROOT / "uv.lock").read_text(), re.M))
    assert "numpy" in locked
    for requirement in (UNLOCKED, UNLOCKED_TOOL):
        assert re.split(r"[<>=!~; \[]", requirement)[0] not in locked


def test_a_product_dependency_not_in_the_lock_fails_lock_check(uv: Path, tmp_path: Path) -> None:
    data = pyproject()
    data["project"]["dependencies"].append(UNLOCKED)
    result = lock_check(project_copy(tmp_path, data))
    assert result.returncode != 0
    assert MISMATCH in result.stderr
    assert "make lock" in result.stderr


def test_a_dev_tool_not_in_the_lock_fails_lock_check(uv: Path, tmp_path: Path) -> None:
    data = pyproject()
    data["project"]["optional-dependencies"]["dev"].append(UNLOCKED_TOOL)
    result = lock_check(project_copy(tmp_path, data))
    assert result.returncode != 0
    assert MISMATCH in result.stderr


def test_the_venv_is_installed_from_the_lock_frozen() -> None:
    """`make .venv` and the demo's install never re-resolve: `uv sync --frozen`, uv pinned."""
    makefile = (REPO_ROOT / "Makefile").read_text()
    assert re.search(r"^UV_VERSION := \d+\.\d+\.\d+$", makefile, re.M)
    assert re.search(r"^UV_SYNC := .*\$\(UV\) sync --frozen ", makefile, re.M)
    assert re.search(r"^test: lock-check ", makefile, re.M)
    assert "pip install" not in makefile.replace("pip install --quiet uv==$(UV_VERSION)", "")


def test_ci_runs_the_makefile_test_target() -> None:
    script = (REPO_ROOT / ".ci" / "run").read_text()
    commands = [line for line in script.splitlines() if "make" in line.split()]
    assert commands == ['CI="${CI:-1}" make test']
    assert "pip install" not in script
