"""The robot stand-in: the profile's URDF in pybullet, position-controlled, one step per period.

Each :class:`RobotSim` owns its own physics client (DIRECT by default, a window with
``gui=True``), so several can run in one process. ``command`` sets the joint position targets
(pybullet's POSITION_CONTROL motors), ``step`` advances the world by exactly one control period
(one ``stepSimulation`` of ``period_s``), ``read_positions`` fills a caller's array with the
measured joint positions. The robot starts at the profile's home pose (the calibration pose)
unless ``initial_rad`` says otherwise.

The hot-path methods allocate nothing beyond what pybullet's API forces (the lists it takes and
the tuples it returns).
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import numpy.typing as npt

from c5g_client.errors import ConfigError, ProfileError
from c5g_client.profile import JOINT_COUNT, RobotProfile
from lpc.bullet import PhysicsClientOwner, pybullet

__all__ = ["GRAVITY_M_S2", "POSITION_GAIN", "VELOCITY_GAIN", "RobotSim"]

FloatArray = npt.NDArray[np.float64]

GRAVITY_M_S2 = 9.81
# pybullet's POSITION_CONTROL motor solves, under the joint's force limit, for the joint velocity
#   v_next = kp * (q_target - q) / dt + v + kd * (v_target - v)
# With kp = 1, kd = 1 and v_target = 0 this is v_next = (q_target - q) / dt: the joint reaches the
# commanded position at the end of the step (a stiff, well-tuned servo, as a real Comau axis is).
# A velocity feed-forward would add to that and overshoot, so none is given. Measured with
# benchmarks/bench_kinematics.py: ~1e-6 rad tracking error on a smooth in-limit move.
POSITION_GAIN = 1.0
VELOCITY_GAIN = 1.0
# Where the GUI camera looks: the middle of the work envelope, from the front left.
GUI_CAMERA = {"cameraDistance": 2.6, "cameraYaw": 45.0, "cameraPitch": -20.0}
GUI_CAMERA_TARGET_M = (0.3, 0.0, 0.8)
# Motor torque limit as a multiple of the URDF effort: the URDF gives a continuous rating, the
# servo may use its peak torque to follow an in-limit command.
PEAK_EFFORT_FACTOR = 3.0


class RobotSim(PhysicsClientOwner):
    """One pybullet world holding one position-controlled robot."""

    __slots__ = (
        "_body",
        "_client",
        "_forces",
        "_indices",
        "_kd",
        "_kp",
        "_target",
        "_velocity",
        "period_s",
        "profile",
    )

    def __init__(
        self,
        profile: RobotProfile,
        period_s: float,
        *,
        gui: bool = False,
        initial_rad: npt.ArrayLike | None = None,
    ) -> None:
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ConfigError(f"period_s must be positive and finite, got {period_s}")
        self.profile = profile
        self.period_s = period_s
        start = np.array(profile.home_rad if initial_rad is None else initial_rad, dtype=np.float64)
        if start.shape != (JOINT_COUNT,) or not np.all(np.isfinite(start)):
            raise ConfigError(f"initial_rad must be six finite values, got {start}")
        if np.any(start < profile.position_min_rad) or np.any(start > profile.position_max_rad):
            raise ConfigError(f"initial_rad {start.tolist()} is outside the joint limits")
        self._client = -1
        if gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
            # pybullet's GUI would end the whole process ("cannot connect to X server").
            raise ConfigError("the pybullet GUI needs a display: DISPLAY is not set")
        client = int(pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT))
        if client < 0:
            mode = "GUI (is there a display?)" if gui else "DIRECT"
            raise ConfigError(f"pybullet could not open a {mode} physics client")
        self._client = client
        try:
            self._body = self._load(profile)
        except Exception:
            self.close()
            raise
        self._indices = self._joint_indices(profile)
        if gui:
            pybullet.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0, physicsClientId=client)
            pybullet.resetDebugVisualizerCamera(
                cameraTargetPosition=GUI_CAMERA_TARGET_M, physicsClientId=client, **GUI_CAMERA
            )
        pybullet.setGravity(0.0, 0.0, -GRAVITY_M_S2, physicsClientId=client)
        pybullet.setTimeStep(period_s, physicsClientId=client)
        self._forces = self._motor_forces()
        self._kp = [POSITION_GAIN] * JOINT_COUNT
        self._kd = [VELOCITY_GAIN] * JOINT_COUNT
        self._velocity = [0.0] * JOINT_COUNT
        self._target = start.tolist()
        for index, value in zip(self._indices, self._target, strict=True):
            pybullet.resetJointState(self._body, index, value, 0.0, physicsClientId=client)
        self.command(start)

    def _load(self, profile: RobotProfile) -> int:
        try:
            return int(
                pybullet.loadURDF(
                    str(profile.urdf_path),
                    useFixedBase=True,
                    flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                    physicsClientId=self._client,
                )
            )
        except pybullet.error as exc:
            raise ProfileError(f"{profile.urdf_path}: pybullet cannot load the URDF") from exc

    def _joint_indices(self, profile: RobotProfile) -> list[int]:
        by_name: dict[str, int] = {}
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=self._client)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=self._client)
            by_name[info[1].decode()] = index
        missing = [name for name in profile.joint_names if name not in by_name]
        if missing:
            self.close()
            raise ProfileError(f"{profile.urdf_path}: no joints named {missing}")
        return [by_name[name] for name in profile.joint_names]

    def _motor_forces(self) -> list[float]:
        forces = []
        for index in self._indices:
            effort = pybullet.getJointInfo(self._body, index, physicsClientId=self._client)[10]
            forces.append(PEAK_EFFORT_FACTOR * float(effort))
        return forces

    @property
    def body_id(self) -> int:
        return self._body

    def command(self, position_rad: FloatArray) -> None:
        """Set the position targets of the six joints, reached at the end of the next step."""
        target = position_rad.tolist()
        self._target = target
        pybullet.setJointMotorControlArray(
            self._body,
            self._indices,
            pybullet.POSITION_CONTROL,
            targetPositions=target,
            targetVelocities=self._velocity,
            forces=self._forces,
            positionGains=self._kp,
            velocityGains=self._kd,
            physicsClientId=self._client,
        )

    def step(self) -> None:
        """Advance the world by one period (one ``stepSimulation``)."""
        pybullet.stepSimulation(physicsClientId=self._client)

    def read_positions(self, out: FloatArray) -> FloatArray:
        """Fill ``out`` (shape (6,)) with the measured joint positions and return it."""
        states = pybullet.getJointStates(self._body, self._indices, physicsClientId=self._client)
        for axis in range(JOINT_COUNT):
            out[axis] = states[axis][0]
        return out
