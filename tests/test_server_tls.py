"""Optional TLS on the link: the same packets, encrypted; a bad certificate is one clear line."""

from __future__ import annotations

import json
import shutil
import socket
import ssl
import subprocess
from pathlib import Path

import pytest

from protocol import PACKET_SIZE
from teleop_server.cli import EXIT_FAILURE, EXIT_USAGE, main
from tests.conftest import ProcessGroup
from tests.test_server import (
    IO_TIMEOUT_S,
    connect,
    decode_all,
    expected_packets,
    finish,
    read_until_eof,
    start_server,
    write_recording,
)


@pytest.fixture
def certificate(tmp_path: Path) -> tuple[Path, Path]:
    """A throw-away self-signed certificate for 127.0.0.1 and its key."""
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("openssl is needed to make a test certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        [openssl, "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
         "-nodes", "-keyout", str(key), "-out", str(cert), "-days", "1",
         "-subj", "/CN=teleop-test", "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True, capture_output=True, timeout=IO_TIMEOUT_S,
    )  # fmt: skip
    return cert, key


def test_tls_link_carries_the_same_packets(
    processes: ProcessGroup, port: int, tmp_path: Path, certificate: tuple[Path, Path]
) -> None:
    cert, key = certificate
    recording = write_recording(tmp_path / "rec.jsonl", 30)
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", str(recording), "--pace", "none", "--once",
        "--wait-clients", "1", "--tls-cert", str(cert), "--tls-key", str(key),
    )  # fmt: skip
    context = ssl.create_default_context(cafile=str(cert))
    with (
        connect(port) as raw,
        context.wrap_socket(raw, server_hostname="127.0.0.1") as tls,
    ):
        data = read_until_eof(tls)
    code, log = finish(server, log_path)
    assert code == 0, log
    assert "over TLS" in log
    packets = decode_all(data)
    assert [p.seq for p in packets] == list(range(1, 31))
    assert [
        data[i : i + PACKET_SIZE] for i in range(0, len(data), PACKET_SIZE)
    ] == expected_packets(recording, "joints")


def test_a_certificate_that_cannot_be_loaded_is_one_line_and_exit_1(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, port: int
) -> None:
    bogus = tmp_path / "bogus.pem"
    bogus.write_text("not a certificate\n")
    assert main(["--tls-cert", str(bogus), "--port", str(port)]) == EXIT_FAILURE
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("teleop-server: error: ")]
    assert len(errors) == 1, err
    assert "bogus.pem" in errors[0]
    assert "Traceback" not in err
    with socket.socket() as probe:  # nothing was left listening
        assert probe.connect_ex(("127.0.0.1", port)) != 0


def test_a_key_without_a_certificate_is_a_usage_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert main(["--tls-key", str(tmp_path / "key.pem")]) == EXIT_USAGE
    assert "--tls-cert" in capsys.readouterr().err


def test_the_client_follows_a_tls_server_end_to_end(
    processes: ProcessGroup, port: int, tmp_path: Path, certificate: tuple[Path, Path]
) -> None:
    """`teleop-server --tls-cert/--tls-key` and `c5g-client --tls-ca` as two real processes: the
    client connects once, applies targets and accounts for every packet."""
    cert, key = certificate
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", "synthetic", "--tls-cert", str(cert),
        "--tls-key", str(key),
    )  # fmt: skip
    report_path = tmp_path / "report.json"
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", "2", "--no-realtime",
        "--tls-ca", str(cert), "--report", str(report_path),
    )  # fmt: skip
    _, err = client.communicate(timeout=60)
    assert client.returncode == 0, err.decode()
    assert server.poll() is None
    report = json.loads(report_path.read_text())
    packets = report["packets"]
    assert report["link"]["connects"] == 1
    assert packets["applied"] > 0
    assert packets["received"] == sum(
        packets[k] for k in ("applied", "superseded", "stale", "ignored", "rejected")
    )


def test_the_client_refuses_a_tls_ca_file_that_cannot_be_loaded(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, port: int
) -> None:
    from c5g_client.cli import main as client_main

    bogus = tmp_path / "bogus-ca.pem"
    bogus.write_text("not a certificate\n")
    code = client_main(["--port", str(port), "--duration", "0.1", "--no-realtime",
                        "--tls-ca", str(bogus)])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    assert "c5g-client: error:" in err and "bogus-ca.pem" in err
    assert "Traceback" not in err
