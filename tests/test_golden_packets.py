"""The ROS-PC's output for fixed inputs is the reference's (`tests/golden/packets.npz`, written
by `python -m tests.golden_packets`): a restructuring of the code changes no packet.

Each case's packets (numbered and packed as the server sends them) must have the reference's
count, seqs and mode bytes exactly, and its values to 1e-9 (radians; millimetres in ik mode):
bit for bit on the machine that wrote the reference, and within what another CPU's vectorised
maths may round differently. A change meant to change the output rewrites the reference in the
same commit, and says so.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.golden_packets import CASES, GOLDEN, packet_bytes, packet_rows


@pytest.fixture(scope="module")
def golden() -> dict[str, np.ndarray]:
    with np.load(GOLDEN) as data:
        return {name: data[name] for name in data.files}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_packets_are_the_references(golden: dict[str, np.ndarray], name: str) -> None:
    values, seqs, modes = packet_rows(packet_bytes(CASES[name]))
    assert seqs.tolist() == golden[f"{name}.seqs"].tolist()
    assert modes == golden[f"{name}.modes"].tobytes()
    np.testing.assert_allclose(values, golden[f"{name}.values"], rtol=0.0, atol=1e-9)


def test_every_reference_case_is_checked(golden: dict[str, np.ndarray]) -> None:
    assert {key.rsplit(".", 1)[0] for key in golden} == set(CASES)
