"""The NAO stand-in: qibullet's NAO (primitives) in pybullet, arms position-controlled, the base
moved kinematically by the walk velocity, postures crouch and stand.

Every period (`step`):

1. the motors of all 42 revolute joints get their targets: the six arm joints the command of
   the arms' constant-speed motion (`command`), every other joint its posture's value, reached at
   the posture's constant speed (`NaoProfile.posture_speed_fraction`); one ``stepSimulation``;
2. the walk: standing (the legs at the stand posture) and with a live `w` command, the point on
   the floor between the feet moves by the walk velocity in the robot's heading
   (``x += (vx cos ψ - vy sin ψ) dt``, ``y += (vx sin ψ + vy cos ψ) dt``, ``ψ += ω dt``); a
   crouched or moving-posture NAO does not walk. No `w` packet for `walk_timeout_s` (two of the
   server's one-second repeats and a half) or the link down: the velocity becomes 0;
3. the base is put where the feet are flat on the floor at that point (the torso leans as the
   legs fold: the crouch is lower and leans forwards; `lpc.floor.stand_on_floor`, which the
   tools that replay a run use too).

`read_positions` gives the six arm joints' measured angles. Each tick's walk command and base pose
go into a preallocated record (`BaseRecord`) for the trajectory CSV, and the base pose into the
live `floor_pose` the state stream sends (`lpc.components.FloorPoseSource`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from lpc.bullet import PhysicsClientOwner, pybullet
from lpc.floor import stand_on_floor
from lpc.kit import BASE_COLUMNS, POSTURE_COLUMN
from nao_client.config import DEFAULT_WALK_TIMEOUT_S
from nao_client.errors import NaoConfigError, NaoProfileError
from nao_client.profile import ARM_JOINTS, POSTURES, NaoProfile

FloatArray = npt.NDArray[np.float64]

GRAVITY_M_S2 = 9.81
# pybullet's POSITION_CONTROL with kp = kd = 1 and no velocity target reaches the commanded
# position at the end of the step (as c5g_client.sim explains); the motor torque may use a
# multiple of the URDF's continuous effort rating.
POSITION_GAIN = 1.0
VELOCITY_GAIN = 1.0
PEAK_EFFORT_FACTOR = 3.0
POSTURE_REACHED_RAD = 1e-3
"""Legs within this of the stand posture count as standing (walking may start)."""
RECORD_GROWTH_TICKS = 4096
WALK_COLUMNS = ("walk_vx", "walk_vy", "walk_omega", POSTURE_COLUMN, *BASE_COLUMNS)
"""The extra trajectory CSV columns of a NAO run (m/s, rad/s, 0 crouch / 1 stand, then the
floating base's `lpc.kit.BASE_COLUMNS`: m, m, rad)."""
GUI_CAMERA = {"cameraDistance": 1.2, "cameraYaw": 30.0, "cameraPitch": -20.0}


class LinkState(Protocol):
    @property
    def connected(self) -> bool: ...


@dataclass(frozen=True, slots=True, kw_only=True)
class BaseRecord:
    """Per tick: the walk command in force (posture 1 standing) and the base's pose on the floor."""

    columns: dict[str, FloatArray]


class NaoSim(PhysicsClientOwner):
    """One pybullet world holding one NAO."""

    def __init__(
        self,
        profile: NaoProfile,
        period_s: float,
        *,
        gui: bool = False,
        walk_timeout_s: float = DEFAULT_WALK_TIMEOUT_S,
        link: LinkState | None = None,
    ) -> None:
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise NaoConfigError(f"period_s must be positive and finite, got {period_s}")
        if not walk_timeout_s > 0.0:
            raise NaoConfigError(f"walk_timeout_s must be positive, got {walk_timeout_s}")
        self.profile = profile
        self.period_s = period_s
        self._link = link
        self._walk_timeout_ticks = max(1, round(walk_timeout_s / period_s))
        self._client = int(pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT))
        if self._client < 0:
            raise NaoConfigError("pybullet could not open a physics client")
        client = self._client
        try:
            self._body = int(
                pybullet.loadURDF(
                    str(profile.urdf),
                    useFixedBase=True,
                    flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                    physicsClientId=client,
                )
            )
        except pybullet.error as exc:
            self.close()
            raise NaoProfileError(f"{profile.urdf}: pybullet cannot load the URDF") from exc
        by_name: dict[str, int] = {}
        self._sole = -1
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=client)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=client)
            by_name[info[1].decode()] = index
            if info[12].decode() == profile.sole_link:
                self._sole = index
        if self._sole < 0:
            self.close()
            raise NaoProfileError(f"{profile.urdf}: no link named {profile.sole_link!r}")
        names = [j.name for j in profile.joints]
        self._indices = [by_name[n] for n in names]
        self._arm_slots = [names.index(n) for n in ARM_JOINTS]
        self._arm_indices = [by_name[n] for n in ARM_JOINTS]
        self._forces = [
            PEAK_EFFORT_FACTOR
            * float(pybullet.getJointInfo(self._body, i, physicsClientId=client)[10])
            for i in self._indices
        ]
        self._kp = [POSITION_GAIN] * len(names)
        self._kd = [VELOCITY_GAIN] * len(names)
        self._zero = [0.0] * len(names)
        self._postures = {p: np.array([profile.posture_rad(p)[n] for n in names]) for p in POSTURES}
        self._posture_step = np.array(
            [profile.posture_speed_fraction * j.velocity_rad_s * period_s for j in profile.joints]
        )
        self._legs = np.ones(len(names), dtype=bool)
        self._legs[self._arm_slots] = False
        # Joint targets of the tick: the crouch posture at start (paper V: NAO starts crouched).
        self._joints = self._postures["crouch"].copy()
        self._delta = np.zeros(len(names))
        for index, value in zip(self._indices, self._joints.tolist(), strict=True):
            pybullet.resetJointState(self._body, index, value, 0.0, physicsClientId=client)
        pybullet.setGravity(0.0, 0.0, -GRAVITY_M_S2, physicsClientId=client)
        pybullet.setTimeStep(period_s, physicsClientId=client)
        if gui:
            pybullet.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0, physicsClientId=client)
            pybullet.resetDebugVisualizerCamera(
                cameraTargetPosition=(0.0, 0.0, 0.3), physicsClientId=client, **GUI_CAMERA
            )
        # The walk: the commanded velocity and posture, and the floor point between the feet.
        self.standing_commanded = False
        self._vx = self._vy = self._omega = 0.0
        self._ticks_since_walk = 0
        self.walk_timeouts = 0
        self.x_m = 0.0
        self.y_m = 0.0
        self.yaw_rad = 0.0
        self.floor_pose = np.zeros(4)
        """Live: x (m), y (m), yaw (rad), posture commanded (0 crouch, 1 stand); after `step`."""
        self._record = np.zeros((RECORD_GROWTH_TICKS, len(WALK_COLUMNS)))
        self._recorded = 0
        self._place_base()

    # -- the walk command (from the target stage, inside the tick) -------------------------------
    def set_walk(self, vx_m_s: float, vy_m_s: float, omega_rad_s: float, standing: bool) -> None:
        """A `w` packet's command: the velocity and posture in force until the next one."""
        self.standing_commanded = standing
        self._vx, self._vy, self._omega = vx_m_s, vy_m_s, omega_rad_s
        self._ticks_since_walk = 0

    @property
    def standing(self) -> bool:
        """True once the legs are at the stand posture (walking may start)."""
        stand = self._postures["stand"]
        return bool(
            self.standing_commanded
            and np.all(np.abs(self._joints[self._legs] - stand[self._legs]) < POSTURE_REACHED_RAD)
        )

    # -- the interface of the LPC's loop ---------------------------------------------------------
    def command(self, position_rad: FloatArray) -> None:
        """The six arm joints' targets for the next step."""
        self._joints[self._arm_slots] = position_rad

    def step(self) -> None:
        """Advance one period: posture, motors, physics, walk, base."""
        joints = self._joints
        goal = self._postures["stand" if self.standing_commanded else "crouch"]
        delta = self._delta
        np.subtract(goal, joints, out=delta)
        np.clip(delta, -self._posture_step, self._posture_step, out=delta)
        delta[self._arm_slots] = 0.0
        joints += delta
        pybullet.setJointMotorControlArray(
            self._body,
            self._indices,
            pybullet.POSITION_CONTROL,
            targetPositions=joints.tolist(),
            targetVelocities=self._zero,
            forces=self._forces,
            positionGains=self._kp,
            velocityGains=self._kd,
            physicsClientId=self._client,
        )
        pybullet.stepSimulation(physicsClientId=self._client)
        self._walk()
        self._place_base()

    def read_positions(self, out: FloatArray) -> FloatArray:
        """Fill ``out`` (6,) with the measured arm joint angles."""
        states = pybullet.getJointStates(
            self._body, self._arm_indices, physicsClientId=self._client
        )
        for k in range(len(ARM_JOINTS)):
            out[k] = states[k][0]
        return out

    # -- inside step -----------------------------------------------------------------------------
    def _walk(self) -> None:
        self._ticks_since_walk += 1
        live = self._ticks_since_walk <= self._walk_timeout_ticks and (
            self._link is None or self._link.connected
        )
        if not live and (self._vx or self._vy or self._omega):
            self._vx = self._vy = self._omega = 0.0
            self.walk_timeouts += 1
        vx = vy = omega = 0.0
        if self.standing:
            vx, vy, omega = self._vx, self._vy, self._omega
            dt = self.period_s
            yaw = self.yaw_rad
            c, s = math.cos(yaw), math.sin(yaw)
            self.x_m += (vx * c - vy * s) * dt
            self.y_m += (vx * s + vy * c) * dt
            self.yaw_rad = yaw + omega * dt
        k = self._recorded
        if k == self._record.shape[0]:
            self._record = np.concatenate([self._record, np.zeros_like(self._record)])
        row = self._record[k]
        row[0], row[1], row[2] = vx, vy, omega
        row[3] = 1.0 if self.standing_commanded else 0.0
        row[4], row[5], row[6] = self.x_m, self.y_m, self.yaw_rad
        self.floor_pose[:] = row[4], row[5], row[6], row[3]
        self._recorded = k + 1

    def _place_base(self) -> None:
        """Put the base where the sole is flat on the floor under the walk's floor point."""
        stand_on_floor(self._client, self._body, self._sole, self.x_m, self.y_m, self.yaw_rad)

    # -- after the run ---------------------------------------------------------------------------
    def base_record(self) -> BaseRecord:
        """The per-tick walk command and base pose (one row per `step`)."""
        rows = self._record[: self._recorded]
        return BaseRecord(columns={n: rows[:, i].copy() for i, n in enumerate(WALK_COLUMNS)})

    def torso_height_m(self) -> float:
        pos, _ = pybullet.getBasePositionAndOrientation(self._body, physicsClientId=self._client)
        return float(pos[2])

    @property
    def body_id(self) -> int:
        return self._body
