"""The C5G Open modality state machine and each modality's arithmetic (thesis 3.1.1)."""

from __future__ import annotations

import numpy as np
import pytest

from c5g_client.errors import ModalityError
from c5g_client.modality import Modality, ModalityMachine

HELD = np.array([0.1, 0.2, -1.5, 0.0, 1.5, 0.3])
VALUES = (0.01, -0.02, 0.03, -0.04, 0.05, -0.06)
CURRENT = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
POSITION_MODALITIES = [
    Modality.CRCOPEN_POS_ABSOLUTE,
    Modality.CRCOPEN_POS_RELATIVE,
    Modality.CRCOPEN_POS_ADDITIVE,
]


def test_modality_values_are_the_comau_names() -> None:
    assert [m.value for m in Modality] == [
        "CRCOPEN_LISTEN",
        "CRCOPEN_POS_ABSOLUTE",
        "CRCOPEN_POS_RELATIVE",
        "CRCOPEN_POS_ADDITIVE",
    ]
    assert str(Modality.CRCOPEN_POS_ABSOLUTE) == "CRCOPEN_POS_ABSOLUTE"


def test_the_machine_starts_in_listen_where_targets_are_not_applied() -> None:
    machine = ModalityMachine()
    assert machine.modality is Modality.CRCOPEN_LISTEN
    out = np.full(6, 7.0)
    assert machine.target(VALUES, CURRENT, out) is False
    np.testing.assert_array_equal(out, np.full(6, 7.0))


@pytest.mark.parametrize("modality", POSITION_MODALITIES)
def test_a_position_modality_is_entered_from_listen(modality: Modality) -> None:
    machine = ModalityMachine()
    machine.enter(modality, HELD)
    assert machine.modality is modality
    np.testing.assert_array_equal(machine.held_position, HELD)


@pytest.mark.parametrize("first", POSITION_MODALITIES)
@pytest.mark.parametrize("second", POSITION_MODALITIES)
def test_switching_between_position_modalities_must_pass_through_listen(
    first: Modality, second: Modality
) -> None:
    machine = ModalityMachine()
    machine.enter(first, HELD)
    with pytest.raises(ModalityError, match="only from CRCOPEN_LISTEN"):
        machine.enter(second, HELD + 1.0)
    assert machine.modality is first
    np.testing.assert_array_equal(machine.held_position, HELD)
    machine.to_listen()
    machine.enter(second, HELD + 1.0)
    assert machine.modality is second
    np.testing.assert_array_equal(machine.held_position, HELD + 1.0)


def test_entering_listen_is_the_same_as_to_listen() -> None:
    machine = ModalityMachine()
    machine.enter("CRCOPEN_POS_ABSOLUTE", HELD)
    machine.enter(Modality.CRCOPEN_LISTEN, HELD)
    assert machine.modality is Modality.CRCOPEN_LISTEN


def test_an_unknown_modality_or_a_bad_held_position_is_refused() -> None:
    machine = ModalityMachine()
    with pytest.raises(ModalityError, match="unknown modality"):
        machine.enter("CRCOPEN_SPEED", HELD)
    with pytest.raises(ModalityError, match="6 finite"):
        machine.enter(Modality.CRCOPEN_POS_RELATIVE, np.array([0.0, np.nan, 0, 0, 0, 0]))
    with pytest.raises(ModalityError, match="6 finite"):
        machine.enter(Modality.CRCOPEN_POS_RELATIVE, np.zeros(5))
    assert machine.modality is Modality.CRCOPEN_LISTEN


def test_absolute_uses_the_values_as_they_are() -> None:
    machine = ModalityMachine()
    machine.enter(Modality.CRCOPEN_POS_ABSOLUTE, HELD)
    out = np.zeros(6)
    assert machine.target(VALUES, CURRENT, out) is True
    np.testing.assert_array_equal(out, VALUES)


def test_relative_adds_the_values_to_the_position_held_at_entry() -> None:
    machine = ModalityMachine()
    machine.enter(Modality.CRCOPEN_POS_RELATIVE, HELD)
    out = np.zeros(6)
    for _ in range(3):  # the same packet again: the same target, it does not accumulate
        assert machine.target(VALUES, CURRENT, out) is True
        np.testing.assert_allclose(out, HELD + np.array(VALUES))


def test_additive_adds_each_packet_to_the_current_target() -> None:
    machine = ModalityMachine()
    machine.enter(Modality.CRCOPEN_POS_ADDITIVE, HELD)
    target = HELD.copy()
    for k in range(1, 4):  # out aliases the current target: it moves on with every packet
        assert machine.target(VALUES, target, target) is True
        np.testing.assert_allclose(target, HELD + k * np.array(VALUES))


def test_back_in_listen_targets_are_again_not_applied() -> None:
    machine = ModalityMachine()
    machine.enter(Modality.CRCOPEN_POS_ABSOLUTE, HELD)
    machine.to_listen()
    out = np.zeros(6)
    assert machine.target(VALUES, CURRENT, out) is False
    np.testing.assert_array_equal(out, np.zeros(6))


def test_held_position_is_a_copy() -> None:
    machine = ModalityMachine()
    machine.enter(Modality.CRCOPEN_POS_RELATIVE, HELD)
    machine.held_position[0] = 99.0
    np.testing.assert_array_equal(machine.held_position, HELD)
