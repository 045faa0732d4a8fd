"""A recorded run's whole body at each tick, from its robot's description.

The loop drives six joints; the rest of the body (the undriven joints in their posture, a
floating base on the floor) is what the robot's kit describes, replayed as the stand-in moved it
(`robot_body.body`: `BodyPose`, `PostureTrack`). `RunBody` gives that body for each tick of a
run folder's files (`visual.run_files.Run`), `describe_run` the description of the robot that
made the run.
"""

from __future__ import annotations

from lpc.kit import RobotDescription
from robot_body.body import BodyPose, PostureTrack
from visual.errors import RunFilesError
from visual.run_files import Run

__all__ = ["RunBody", "describe_run"]


class RunBody:
    """The whole body at each tick of a recorded run (`Run`), from its robot's description."""

    def __init__(self, run: Run, description: RobotDescription) -> None:
        self.run = run
        self.description = description
        self.floating = description.floating_base is not None
        if self.floating and run.floor is None:
            raise RunFilesError(
                f"{run.folder}: {description.name} walks, but the trajectory has no base columns"
            )
        self._track: PostureTrack | None = None
        if description.postures is not None and run.posture is not None:
            self._track = PostureTrack(description.postures, run.posture, run.period_s)

    @property
    def posture_names(self) -> tuple[str, ...]:
        postures = self.description.postures
        return postures.names if postures is not None else ()

    def at(self, tick: int) -> BodyPose:
        run = self.run
        floor = run.floor
        return BodyPose(
            driven_rad=run.meas[tick],
            undriven_rad=self._track.at(tick) if self._track is not None else None,
            floor=(
                (float(floor[tick, 0]), float(floor[tick, 1]), float(floor[tick, 2]))
                if self.floating and floor is not None
                else None
            ),
        )


def describe_run(run: Run) -> RobotDescription:
    """The description of the robot that made `run` (its kit's, `kits.describe`); RunFilesError
    (one line) for a robot no kit is named for."""
    from kits import describe
    from lpc.errors import LpcError

    try:
        return describe(run.robot)
    except LpcError as exc:
        raise RunFilesError(f"{run.folder}: {exc}") from exc
