"""`teleop-faults`: a scripted ROS-PC that injects faults into the link of a `c5g-client`.

A scenario (JSON, see `teleop_faults.scenario`) is run against the client that connects: valid
streams, NaN/inf values, bad mode bytes, seq going backwards or jumping, a packet byte by byte, a
partial packet then silence, bursts, silence, closed links and a listener that goes away. The peer
counts what it sent and what the client must have counted for it (`teleop_faults.peer`).
"""

from teleop_faults.errors import FaultsError, PeerError, ScenarioError
from teleop_faults.motion import motion_values
from teleop_faults.peer import FaultPeer
from teleop_faults.scenario import (
    Scenario,
    bundled_names,
    load_scenario,
    parse_scenario,
    resolve_scenario,
)

__all__ = [
    "FaultPeer",
    "FaultsError",
    "PeerError",
    "Scenario",
    "ScenarioError",
    "bundled_names",
    "load_scenario",
    "motion_values",
    "parse_scenario",
    "resolve_scenario",
]
