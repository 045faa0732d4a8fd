"""The packages stand on floors, and no import goes up a floor (docs/architecture.md, "Floors").

A package may import its own floor (the cycle checks of `tests/test_import_layers.py` keep that
acyclic) and the floors below it, never one above. Every import counts, also a lazy one inside a
function. The floors are:

0. the ground floor, what both ends read: the wire format, the skeleton's frames, the robot's
   description, the run folder's files (`run_files`), the command lines' helpers, the streams'
   threaded reader (`stream_feed`), the media readers and the pinhole camera (`media`);
1. the robot-neutral runtimes: the LPC's loop (`lpc`) and ROS 2 without ROS (`ros2_wire`), and
   a robot's body and link poses from its description (`robot_body`);
2. the two ends' robot-specific code: the robot kits, the kits by name (`kits`, which the ROS-PC
   reads for the robots' names) and the ROS-PC;
3. the tools that show, watch, bridge or attack a run;
4. the measurement tools, which drive both ends and the tools.
"""

from __future__ import annotations

import pytest

from tests.test_import_layers import GRAPH, PACKAGES, _top

FLOORS: dict[str, int] = {
    "protocol": 0,
    "skeleton": 0,
    "comau_description": 0,
    "teleop_cli": 0,
    "run_files": 0,
    "stream_feed": 0,
    "media": 0,
    "lpc": 1,
    "ros2_wire": 1,
    "robot_body": 1,
    "c5g_client": 2,
    "nao_client": 2,
    "teleop_server": 2,
    "kits": 2,
    "collision": 3,
    "visual": 3,
    "ros2_bridge": 3,
    "teleop_faults": 3,
    "measurement": 4,
}


def upward_imports(graph: dict[str, set[str]], floors: dict[str, int]) -> list[str]:
    """Every `module imports name` of `graph` whose target stands on a higher floor."""
    return sorted(
        f"{module} (floor {floors[_top(module)]}) imports {name} (floor {floors[_top(name)]})"
        for module, imports in graph.items()
        for name in imports
        if floors[_top(name)] > floors[_top(module)]
    )


def test_every_package_has_a_floor() -> None:
    assert sorted(FLOORS) == sorted(PACKAGES)


def test_no_package_imports_a_floor_above_its_own() -> None:
    assert upward_imports(GRAPH, FLOORS) == []


@pytest.mark.parametrize(
    ("graph", "found"),
    [
        ({"lpc.loop": {"protocol.packet"}}, []),
        (
            {"protocol.packet": {"lpc.loop"}},
            ["protocol.packet (floor 0) imports lpc.loop (floor 1)"],
        ),
        (
            {"visual.render": {"measurement.plots"}, "measurement.plots": {"lpc.loop"}},
            ["visual.render (floor 3) imports measurement.plots (floor 4)"],
        ),
    ],
)
def test_an_upward_import_is_found_where_there_is_one(
    graph: dict[str, set[str]], found: list[str]
) -> None:
    """The check itself, on made-up graphs."""
    assert upward_imports(graph, FLOORS) == found
