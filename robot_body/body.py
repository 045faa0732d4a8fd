"""A robot's whole body at a tick: the joints the loop drives, the rest of the URDF, the base.

The loop drives six joints (`lpc.kit.RobotDescription.joint_names`): the CSV and the state stream
measure them. The rest of the body is what the robot's kit describes:

- the undriven joints (`lpc.kit.Postures`: the NAO's legs, head and hands) go towards the
  posture commanded, each at its constant speed. The run records the posture commanded each
  tick (``posture``), not the joints: they are replayed here as the stand-in moves them, one
  period's step a tick (`PostureTrack`: each tick's values of a recorded run, exact to rounding;
  `PostureMotion`: a live stream's, moved by the time between two messages);
- a floating base (`lpc.kit.FloatingBase`) stands where the run's floor pose puts it (the CSV's
  ``base_x``, ``base_y``, ``base_yaw``, or a version 2 state message), placed by
  `lpc.floor.stand_on_floor` as the stand-in places it.

`BodyPose` is one tick's body; `LiveBody` gives it for each message of a state stream (a recorded
run's is `visual.body.RunBody`, over `PostureTrack`). `robot_body.links.RobotLinks.set_body` puts
a robot in it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lpc.kit import Postures, RobotDescription
from protocol.state import StateMessage

__all__ = ["BodyPose", "LiveBody", "PostureMotion", "PostureTrack"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True, kw_only=True)
class BodyPose:
    """One tick's body: the six driven joints (rad), the undriven ones (rad, in the order of
    `PostureMotion.names`; None: as they are) and the floor pose (x m, y m, yaw rad; None: a
    robot fixed to the world)."""

    driven_rad: Sequence[float]
    undriven_rad: FloatArray | None = None
    floor: tuple[float, float, float] | None = None


def _targets(postures: Postures, names: tuple[str, ...]) -> FloatArray:
    return np.array([[values[name] for name in names] for values in postures.joints_rad])


def _toward(start: FloatArray, goal: FloatArray, reach: FloatArray) -> FloatArray:
    """Each joint from `start` towards `goal` by at most `reach` (the stand-in's clipped step)."""
    moved: FloatArray = start + np.clip(goal - start, -reach, reach)
    return moved


class PostureMotion:
    """The undriven joints of a live robot, moved towards the posture commanded."""

    def __init__(self, postures: Postures) -> None:
        self.names: tuple[str, ...] = tuple(postures.speed_rad_s)
        self.posture_names = postures.names
        self._targets = _targets(postures, self.names)
        self.speed_rad_s = np.array([postures.speed_rad_s[name] for name in self.names])
        self.values: FloatArray = self._targets[0].copy()
        """Now: the first posture's until moved (the robot starts in it)."""

    def posture(self, index: int) -> FloatArray:
        """The values of posture `index` (clipped into the known postures)."""
        values: FloatArray = self._targets[min(max(int(index), 0), len(self._targets) - 1)]
        return values

    def jump(self, index: int) -> FloatArray:
        """Be in posture `index` at once (a view that joins a run late shows it reached)."""
        self.values = self.posture(index).copy()
        return self.values

    def advance(self, index: int, elapsed_s: float) -> FloatArray:
        """Move towards posture `index` for `elapsed_s`; the values now."""
        self.values = _toward(
            self.values, self.posture(index), self.speed_rad_s * max(elapsed_s, 0.0)
        )
        return self.values


class PostureTrack:
    """The undriven joints at each tick of a recorded run, from its posture column.

    The stand-in's tick ``k`` moves each joint by at most one period's step towards the posture
    commanded in that tick, from where tick ``k - 1`` left it (the first posture before tick 0).
    Within a stretch of ticks with one posture the joints go straight towards it, so a tick's
    values are the stretch's start values moved by ``n`` steps: only the stretches are kept.
    """

    def __init__(self, postures: Postures, posture: IntArray, period_s: float) -> None:
        motion = PostureMotion(postures)
        self.names = motion.names
        self._motion = motion
        self._step = motion.speed_rad_s * period_s
        changes = np.flatnonzero(np.diff(posture, prepend=-1) != 0)
        self._starts = changes.astype(np.int64)
        self._goals = posture[changes].astype(np.int64)
        values = np.empty((changes.size, len(self.names)))
        previous = motion.values
        for k, start in enumerate(changes):
            values[k] = previous
            if k + 1 < changes.size:
                ticks = int(changes[k + 1] - start)
                previous = _toward(previous, motion.posture(self._goals[k]), self._step * ticks)
        self._from = values

    def at(self, tick: int) -> FloatArray:
        """The undriven joints' values after tick `tick` (the CSV's row `tick`)."""
        k = max(0, int(np.searchsorted(self._starts, tick, side="right")) - 1)
        ticks = tick - int(self._starts[k]) + 1
        return _toward(self._from[k], self._motion.posture(self._goals[k]), self._step * ticks)


class LiveBody:
    """The whole body from a state stream, one message at a time."""

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        self._motion = (
            PostureMotion(description.postures) if description.postures is not None else None
        )
        self._last_ns: int | None = None

    def at(self, state: StateMessage, joints_rad: Sequence[float] | None = None) -> BodyPose:
        """The body of `state` (its measured joints, or `joints_rad` instead: the ghost of a
        target). A message without a floor pose leaves the undriven joints and the base as they
        were."""
        driven = state.measured_rad if joints_rad is None else joints_rad
        floor = state.floor
        motion = self._motion
        if floor is None or motion is None:
            return BodyPose(driven_rad=driven)
        if joints_rad is None:
            if self._last_ns is None:
                motion.jump(floor.posture)
            else:
                motion.advance(floor.posture, (state.release_ns - self._last_ns) / 1e9)
            self._last_ns = state.release_ns
        return BodyPose(
            driven_rad=driven,
            undriven_rad=motion.values,
            floor=(floor.x_m, floor.y_m, floor.yaw_rad),
        )
