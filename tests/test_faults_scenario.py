"""Scenario files of the fault-injection peer: parsing, errors naming the file and the field, the
bundled scenarios, the CLI's handling of a bad scenario, and the peer's own accounting model."""

from __future__ import annotations

import itertools
import json
import math
import signal
import socket
import threading
from pathlib import Path

import pytest

from protocol import PACKET_SIZE, Mode, ProtocolError, decode
from teleop_faults.accounting import ExpectedAccounting
from teleop_faults.cli import main
from teleop_faults.errors import ScenarioError
from teleop_faults.motion import CALIBRATION_POSE_RAD, motion_values
from teleop_faults.peer import FaultPeer
from teleop_faults.scenario import (
    STEP_KINDS,
    BadModeStep,
    BurstStep,
    ValidStep,
    bundled_names,
    load_scenario,
    parse_scenario,
    resolve_scenario,
)
from tests.conftest import ProcessGroup

BUNDLED = (
    "nan-inf",
    "bad-mode",
    "seq-faults",
    "fragmentation",
    "burst",
    "silence",
    "link-loss",
    "listener-down",
    "everything",
)


def test_a_list_of_steps_is_a_scenario() -> None:
    scenario = parse_scenario(
        [{"kind": "valid", "duration_s": 0.5, "rate_hz": 250}, {"kind": "burst", "count": 10}]
    )
    assert scenario.steps == (
        ValidStep(kind="valid", duration_s=0.5, rate_hz=250.0),
        BurstStep(kind="burst", count=10),
    )
    assert scenario.nominal_duration_s == 0.5


def test_an_object_with_steps_and_a_description_is_a_scenario() -> None:
    scenario = parse_scenario({"description": "x", "steps": [{"kind": "silence", "duration_s": 1}]})
    assert scenario.description == "x"
    assert scenario.steps[0].kind == "silence"


def test_defaults_of_every_kind_parse() -> None:
    needs_duration = {"valid", "partial_then_silence", "silence", "listener_down"}
    steps = [
        {"kind": kind, **({"duration_s": 0.1} if kind in needs_duration else {})}
        for kind in STEP_KINDS
    ]
    scenario = parse_scenario(steps)
    assert [step.kind for step in scenario.steps] == list(STEP_KINDS)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ([{"kind": "valid", "duration_s": 1, "rate_hz": 0}], "steps.0.rate_hz: "),
        ([{"kind": "silence", "duration_s": 1}, {"kind": "warp"}], "steps.1: unknown kind"),
        ([{"duration_s": 1}], "steps.0: a step needs a 'kind'"),
        ([{"kind": "valid"}], "steps.0.duration_s: Field required"),
        ([{"kind": "nan", "index": 6}], "steps.0.index: "),
        ([{"kind": "bad_mode", "mode_byte": Mode.JOINTS.byte[0]}], "steps.0.mode_byte: "),
        ([{"kind": "bad_mode", "mode_byte": 256}], "steps.0.mode_byte: "),
        ([{"kind": "seq_jump", "by": 1}], "steps.0.by: "),
        ([{"kind": "burst", "count": 0}], "steps.0.count: "),
        ([{"kind": "burst", "cuont": 5}], "steps.0.cuont: Extra inputs are not permitted"),
        (
            [{"kind": "partial_then_silence", "duration_s": 1, "bytes": PACKET_SIZE}],
            "steps.0.bytes: ",
        ),
        ([{"kind": "partial_then_silence", "duration_s": 1, "then": "x"}], "steps.0.then: "),
        ([], "steps: "),
        ({"steps": [{"kind": "close"}], "extra": 1}, "extra: Extra inputs"),
        ("valid", "scenario: "),
    ],
)
def test_a_bad_scenario_names_the_field(data: object, message: str) -> None:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(data, source="file.json")
    assert str(caught.value).startswith(f"file.json: {message}"), str(caught.value)
    assert "\n" not in str(caught.value)


def test_a_bad_file_names_the_file(tmp_path: Path) -> None:
    bad_json = tmp_path / "broken.json"
    bad_json.write_text('[{"kind": "valid",\n "duration_s": }]')
    with pytest.raises(ScenarioError, match=r"broken\.json:2: malformed JSON"):
        load_scenario(bad_json)
    with pytest.raises(ScenarioError, match=r"missing\.json: no such file"):
        load_scenario(tmp_path / "missing.json")


def test_the_cli_says_one_line_and_exits_2_for_a_bad_scenario(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps([{"kind": "valid", "duration_s": 1}, {"kind": "nan", "index": -1}]))
    assert main(["--scenario", str(path), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"teleop-faults: error: {path}: steps.1.index: Input should be greater than or "
                   "equal to 0"]  # fmt: skip
    assert main(["--scenario", "no-such-scenario"]) == 2
    assert "neither a file nor a bundled scenario" in capsys.readouterr().err
    assert main(["--port", "1"]) == 2
    assert "--scenario is required" in capsys.readouterr().err


def test_the_bundled_scenarios_are_all_there_and_valid() -> None:
    assert set(BUNDLED) <= set(bundled_names())
    for name in bundled_names():
        scenario = load_scenario(resolve_scenario(name))
        assert scenario.description
    everything = {step.kind for step in load_scenario(resolve_scenario("everything")).steps}
    assert everything == set(STEP_KINDS)


def test_the_motion_is_smooth_and_around_the_calibration_pose() -> None:
    assert motion_values(0.0, 0.0, 2.0) == pytest.approx(CALIBRATION_POSE_RAD)
    samples = [motion_values(k * 0.002, 0.2, 2.0) for k in range(1000)]
    for a, b in itertools.pairwise(samples):
        # 0.2 rad at 0.5 Hz: at most 0.2 * pi rad/s, so below 1.3 mrad a 2 ms step.
        assert max(abs(x - y) for x, y in zip(a, b, strict=True)) < 1.3e-3
    for values in samples:
        assert all(abs(v - h) <= 0.2 for v, h in zip(values, CALIBRATION_POSE_RAD, strict=True))


def test_the_accounting_model_follows_the_spec() -> None:
    model = ExpectedAccounting()
    model.new_connection()
    ok = CALIBRATION_POSE_RAD
    nan = (math.nan, *ok[1:])
    model.delivered(5, ok, Mode.JOINTS)  # first of a connection: fresh, no gap
    model.delivered(6, nan, Mode.JOINTS)  # rejected
    model.delivered(7, ok, Mode.JOINTS)  # a gap over 5
    model.delivered(7, ok, Mode.JOINTS)  # stale
    model.delivered(3, ok, Mode.JOINTS)  # stale
    model.delivered(8, ok, b"x")  # bad mode
    model.new_connection()
    model.delivered(1, ok, Mode.CARTESIAN)  # a new sequence
    model.delivered(2, ok, Mode.ARM_ANGLES)  # a NAO mode: bad to the Comau client
    assert model.as_dict() == {
        "packets.received": 8,
        "packets.applied + packets.superseded + packets.ignored": 3,
        "packets.stale": 2,
        "packets.rejected": 3,
        "packets.rejected_non_finite": 1,
        "packets.rejected_bad_mode": 2,
        "packets.seq_gaps": 1,
    }
    assert model.last_accepted_seq == 1
    assert model.last_accepted_values == ok


def test_a_bad_mode_step_takes_another_robots_mode_byte_but_not_a_comau_one() -> None:
    step = parse_scenario([{"kind": "bad_mode", "mode_byte": Mode.WALKING.byte[0]}]).steps[0]
    assert isinstance(step, BadModeStep) and step.mode_byte == 0x77
    with pytest.raises(ScenarioError, match="valid mode byte"):
        parse_scenario([{"kind": "bad_mode", "mode_byte": Mode.CARTESIAN.byte[0]}])


def test_the_peer_writes_what_its_summary_says() -> None:
    """A short scenario against a plain socket reader: the bytes match the summary."""
    scenario = parse_scenario(
        [
            {"kind": "valid", "duration_s": 0.02, "rate_hz": 500},
            {"kind": "nan", "index": 4},
            {"kind": "seq_backwards", "by": 2},
            {"kind": "seq_jump", "by": 5},
            {"kind": "byte_by_byte", "gap_s": 0},
            {"kind": "burst", "count": 100},
        ]
    )
    peer = FaultPeer(scenario, "127.0.0.1", 0, accept_timeout_s=10, hold_s=10)
    result: dict[str, object] = {}
    thread = threading.Thread(target=lambda: result.update(peer.run()))
    thread.start()
    received = bytearray()
    with socket.create_connection(("127.0.0.1", peer.port), timeout=10) as sock:
        while len(received) < (10 + 1 + 1 + 1 + 100) * PACKET_SIZE:
            chunk = sock.recv(65536)
            assert chunk
            received += chunk
    thread.join(timeout=10)
    assert result["completed"] is True
    assert result["packets_sent"] == 113
    assert result["sent"] == {
        "valid": 10, "nan": 1, "seq_backwards": 1, "seq_jump": 1, "byte_by_byte": 1, "burst": 100,
    }  # fmt: skip
    seqs = []
    rejected = 0
    for offset in range(0, len(received), PACKET_SIZE):
        try:
            packet = decode(received[offset : offset + PACKET_SIZE])
        except ProtocolError:
            rejected += 1
            continue
        seqs.append(packet.seq)
    assert rejected == 1
    # 1..10 valid, 11 NaN, 9 backwards, then 16 after the jump of 5, 17.. the burst.
    assert seqs == [*range(1, 11), 9, 16, *range(17, 117)]
    expected = result["expected"]
    assert isinstance(expected, dict)
    assert expected["packets.stale"] == 1 and expected["packets.seq_gaps"] == 1
    assert expected["packets.rejected"] == 1


def test_list_names_every_bundled_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--list"]) == 0
    listed = [line.split(":")[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == list(bundled_names())


def test_a_stopped_peer_still_prints_its_summary(processes: ProcessGroup) -> None:
    peer = processes.start("teleop-faults", "--scenario", "silence", "--port", "0")
    assert peer.stderr is not None
    line = peer.stderr.readline().decode()
    assert line.startswith("teleop-faults: listening on 127.0.0.1:")
    peer.send_signal(signal.SIGTERM)
    out, _ = peer.communicate(timeout=20)
    assert peer.returncode == 1
    summary = json.loads(out)
    assert summary["completed"] is False
    assert summary["connections"] == 0 and summary["packets_sent"] == 0
