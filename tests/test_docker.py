"""docker/: the compose file parses and names commands and flags that exist.

No container engine runs here: this checks the files a user would hand to one. The commands are
parsed with the real argument parsers of `teleop-server` and `c5g-client`.
"""

from __future__ import annotations

import importlib
import re
import tomllib
from argparse import ArgumentParser
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pytest
import yaml

REPO_ROOT = Path(__file__).resolve().parent.parent
DOCKER_DIR = REPO_ROOT / "docker"
COMPOSE_PATH = DOCKER_DIR / "compose.yaml"
DOCKERFILE_PATH = DOCKER_DIR / "Dockerfile"
SERVER, CLIENT = "teleop-server", "c5g-client"
REALTIME_SERVICE = CLIENT

# Compose interpolation: ${VAR}, ${VAR:-default}, ${VAR-default}; $$ is a literal $.
_VARIABLE = re.compile(r"\$\$|\$\{(?P<name>\w+)(?:(?P<sep>:?-)(?P<default>[^}]*))?\}")


def interpolate(text: str, environment: Mapping[str, str]) -> str:
    """`text` with compose variables substituted as `docker compose` would."""

    def substitute(match: re.Match[str]) -> str:
        if match.group(0) == "$$":
            return "$"
        name, sep, default = match["name"], match["sep"], match["default"]
        value = environment.get(name)
        if value is None or (value == "" and sep == ":-"):
            if sep is None:
                raise KeyError(f"compose variable {name} has no default")
            return default
        return value

    return _VARIABLE.sub(substitute, text)


def load_compose() -> dict[str, Any]:
    data = yaml.safe_load(COMPOSE_PATH.read_text())
    if not isinstance(data, dict):
        raise TypeError("compose.yaml is not a mapping")
    return data


def command_of(service: str, environment: Mapping[str, str] | None = None) -> list[str]:
    """The service's command as argv, compose variables at their defaults or from `environment`."""
    command = load_compose()["services"][service]["command"]
    if isinstance(command, str):
        raise TypeError(f"{service}: use the list form of command (no shell splitting)")
    return [interpolate(str(part), environment or {}) for part in command]


def flag_value(argv: list[str], flag: str) -> str:
    """The value of `--flag=value` or `--flag value` in argv."""
    for index, arg in enumerate(argv):
        if arg.startswith(flag + "="):
            return arg.split("=", 1)[1]
        if arg == flag:
            return argv[index + 1]
    raise KeyError(flag)


def project_scripts() -> dict[str, str]:
    pyproject = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())
    scripts: dict[str, str] = pyproject["project"]["scripts"]
    return scripts


# --- the files -----------------------------------------------------------------------------------


def test_compose_file_parses_with_both_services_on_one_network() -> None:
    services = load_compose()["services"]
    assert set(services) >= {SERVER, CLIENT}
    server_networks = set(services[SERVER]["networks"])
    client_networks = set(services[CLIENT]["networks"])
    assert server_networks & client_networks
    assert set(load_compose()["networks"]) >= server_networks | client_networks


def test_every_service_command_is_a_registered_console_script() -> None:
    scripts = project_scripts()
    for name, service in load_compose()["services"].items():
        command = service["command"]
        assert isinstance(command, list), f"{name}: list form, no shell"
        assert command[0] in scripts, f"{name}: {command[0]} is not in [project.scripts]"


def test_both_services_run_the_image_built_from_the_dockerfile() -> None:
    for name, service in load_compose()["services"].items():
        build = service["build"]
        context = (COMPOSE_PATH.parent / build["context"]).resolve()
        assert context == REPO_ROOT, name
        assert (context / build["dockerfile"]).resolve() == DOCKERFILE_PATH, name
        assert service["image"] == load_compose()["services"][SERVER]["image"], name


def test_dockerfile_is_python_3_11_slim_and_installs_the_project() -> None:
    text = DOCKERFILE_PATH.read_text()
    assert re.search(r"^ARG PYTHON_IMAGE=python:3\.11-slim$", text, re.MULTILINE)
    assert re.search(r"^FROM \$\{PYTHON_IMAGE\}", text, re.MULTILINE)
    assert "pip wheel --wheel-dir /wheels --no-deps ." in text
    assert "comau-teleop" in text
    assert tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]["name"] == (
        "comau-teleop"
    )


def test_dockerfile_installs_the_versions_of_the_lock_with_the_makefiles_uv() -> None:
    text = DOCKERFILE_PATH.read_text()
    makefile = (REPO_ROOT / "Makefile").read_text()
    (uv_version,) = re.findall(r"^UV_VERSION := (\S+)$", makefile, re.MULTILINE)
    assert re.findall(r"pip install uv==(\S+)", text) == [uv_version]
    assert "uv export --frozen --no-emit-project" in text
    assert "--require-hashes --requirement /requirements.txt" in text
    assert "uv.lock" not in (DOCKER_DIR / "Dockerfile.dockerignore").read_text().split()


def test_build_context_leaves_out_the_virtualenv_and_git() -> None:
    ignored = (DOCKER_DIR / "Dockerfile.dockerignore").read_text().split()
    assert {".venv", ".git", "runs"} <= set(ignored)


def test_client_has_the_realtime_capability_and_limits() -> None:
    service = load_compose()["services"][REALTIME_SERVICE]
    assert "SYS_NICE" in service["cap_add"]
    assert service["ulimits"]["rtprio"] == 99
    assert service["ulimits"]["memlock"] == -1


def test_client_connects_to_the_server_service_on_its_port() -> None:
    server, client = command_of(SERVER), command_of(CLIENT)
    assert flag_value(client, "--host") == SERVER
    assert flag_value(client, "--port") == flag_value(server, "--port")
    assert flag_value(server, "--host") == "0.0.0.0"
    assert flag_value(server, "--source") == "synthetic"


def test_server_port_is_published_on_host_loopback() -> None:
    (mapping,) = load_compose()["services"][SERVER]["ports"]
    host_ip, host_port, container_port = interpolate(mapping, {}).split(":")
    assert host_ip == "127.0.0.1"
    assert container_port == flag_value(command_of(SERVER), "--port")
    assert interpolate(mapping, {"TELEOP_PORT": "6000"}).split(":")[1] == "6000"
    assert host_port == "5000"


def test_output_paths_are_on_the_mounted_volume() -> None:
    services = load_compose()["services"]
    for name, flags in ((SERVER, ["--send-log"]), (CLIENT, ["--report", "--trajectory"])):
        mounts = [str(v).split(":")[1] for v in services[name]["volumes"]]
        for flag in flags:
            path = flag_value(command_of(name), flag)
            assert any(path.startswith(mount.rstrip("/") + "/") for mount in mounts), (name, flag)


def test_every_compose_variable_is_documented_with_its_default() -> None:
    readme = (DOCKER_DIR / "README.md").read_text()
    text = COMPOSE_PATH.read_text()
    variables = {m["name"]: m["default"] for m in _VARIABLE.finditer(text) if m["name"]}
    assert variables
    for name, default in variables.items():
        assert re.search(rf"\| `{name}` \| `{re.escape(default)}` \|", readme), name


def test_interpolation_follows_compose_rules() -> None:
    assert interpolate("a${X:-1}b", {}) == "a1b"
    assert interpolate("${X:-1}", {"X": ""}) == "1"
    assert interpolate("${X-1}", {"X": ""}) == ""
    assert interpolate("${X:-1}", {"X": "7"}) == "7"
    assert interpolate("$${X}", {}) == "${X}"
    with pytest.raises(KeyError):
        interpolate("${X}", {})


# --- the flags, parsed by the real command-line parsers -----------------------------------------


def real_parser(module_name: str, builders: tuple[str, ...]) -> ArgumentParser:
    """The CLI's own parser, or a skip that says why it cannot be had yet."""
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        pytest.skip(f"{module_name} does not exist yet ({exc}); its flags cannot be checked")
    for name in builders:
        builder: Callable[[], ArgumentParser] | None = getattr(module, name, None)
        if builder is not None:
            return builder()
    pytest.skip(f"{module_name} has no parser builder ({', '.join(builders)})")


def assert_flags_spelled_out(parser: ArgumentParser, argv: list[str]) -> None:
    """Every flag is one the parser defines, in full: argparse would also take `--period` for
    `--period-ms`, which breaks the day another flag starts the same way."""
    # argparse has no public list of its option strings; this mapping is what parse_args uses.
    known = set(parser._option_string_actions)
    for arg in argv:
        if arg.startswith("--"):
            flag = arg.split("=", 1)[0]
            assert flag in known, f"{flag} is not a flag of {parser.prog}"


@pytest.mark.parametrize(
    "environment",
    [{}, {"TELEOP_MODE": "ik", "TELEOP_RATE_HZ": "60"}],
    ids=["defaults", "overridden"],
)
def test_server_command_is_accepted_by_the_teleop_server_parser(
    environment: dict[str, str],
) -> None:
    parser = real_parser("teleop_server.cli", ("build_parser", "_server_parser"))
    argv = command_of(SERVER, environment)[1:]
    assert_flags_spelled_out(parser, argv)
    namespace = parser.parse_args(argv)
    from teleop_server.cli import COMMAND_LINE

    config = COMMAND_LINE.validate(vars(namespace))  # flags by key: filter.window
    assert config.host == "0.0.0.0"
    assert config.source == "synthetic"
    assert config.wait_clients == 1
    assert config.mode == environment.get("TELEOP_MODE", "joints")


@pytest.mark.parametrize(
    "environment",
    [
        {},
        {
            "C5G_DURATION_S": "5",
            "C5G_PERIOD_MS": "4",
            "C5G_INTERPOLATOR": "stop-and-go",
            "C5G_PRIORITY": "50",
        },
    ],
    ids=["defaults", "overridden"],
)
def test_client_command_is_accepted_by_the_c5g_client_parser(
    environment: dict[str, str], tmp_path: Path
) -> None:
    parser = real_parser("c5g_client.cli", ("build_parser",))
    from c5g_client.cli import parse_config

    # The container's /out is a volume; here the report paths point into a writable folder,
    # since parse_config checks that they can be written before a run starts.
    argv = [arg.replace("=/out/", f"={tmp_path}/") for arg in command_of(CLIENT, environment)[1:]]
    assert_flags_spelled_out(parser, argv)
    config = parse_config(argv)
    assert config.host == SERVER
    assert config.realtime
    assert config.duration_s == float(environment.get("C5G_DURATION_S", "30"))
    assert config.priority == int(environment.get("C5G_PRIORITY", "80"))


def test_a_flag_the_client_does_not_know_is_refused_by_that_parser() -> None:
    """The parser check above can fail: an unknown flag is an error, not ignored."""
    parser = real_parser("c5g_client.cli", ("build_parser",))
    with pytest.raises(Exception, match="unrecognized"):
        parser.parse_args(["--host=teleop-server", "--no-such-flag"])
