"""Retargeting: direct joint remapping q1..q6 and the IK target (SPEC section 4, thesis 4.2.3).

Frames. Skeleton points arrive in the camera optical frame (x right, y down, z forward). Every
formula below works in the *robot-aligned* frame of thesis 4.2.3.3, `X = -z, Y = x, Z = -y`
(X towards the camera, Y to the operator's left, Z up; a proper rotation, `to_robot_frame`), except
the wrist quaternion of joint 4, which SPEC and thesis 4.2.1 define in the camera frame.

Driving arm. The left arm drives by default (`RetargetConfig.arm`). `hand`, `shoulder`, `elbow`,
`wrist`, `fingertip` are the driving arm's. The shoulder line of joints 2 and 5 is
`left_shoulder - right_shoulder` whichever arm drives (SPEC section 4: the operator's body
direction), so with the right arm a step towards the camera turns joint 2 the same way as with
the left, and a hand bent up gives the same sign of q5.

Holding. `Retargeter.step` returns None for an invalid frame (no neck, a shoulder or the driving
hand); such a frame changes no state. In a valid frame, a joint whose vectors are missing or
degenerate (shorter than `DEGENERATE_NORM_M`) keeps its previous value, 0 before any.

Continuity. These are the raw values of one frame; `teleop_server.continuous` unwraps them along
time before the filter (the pipeline does it).

Wrist. Joints 4 and 5 are the continuous wrist of `teleop_server.wrist` by default (`wrist =
"continuous"`: the spherical-wrist angles of the hand in the forearm frame, continuous along time
and inside joints 4 and 5's limits, with a singular band); `wrist = "thesis"` keeps eqs.
4.9-4.12 exactly (`joint4_rad`, `joint5_rad`).

Ranges of the raw joint values: q1 in [-pi, pi], q2 in [-pi/2, pi/2], q3 in [-3pi/2, pi/2] (not
wrapped: joint 3's range, -170°..0°, is centred near -90°, and wrapping near -pi would flip a
raised-arm target from one limit to the other), q6 = 0; the thesis wrist's q4 in [-pi/2, pi/2],
q5 in [-pi, pi]; the continuous wrist's inside joints 4 and 5's limits.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from teleop_server.errors import RetargetError
from teleop_server.hand import DEGENERATE_NORM_M, hand_segment_from_cloud, wrist_quaternion
from teleop_server.skeleton import SkeletonFrame
from teleop_server.wrist import (
    DEFAULT_SINGULAR_BAND_DEG,
    MAX_SINGULAR_BAND_DEG,
    ContinuousWrist,
    comau_wrist_limits,
    hand_in_forearm,
)

Vec3 = tuple[float, float, float]

HALF_PI = 0.5 * math.pi

CAMERA_TO_ROBOT = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
"""Thesis 4.2.3.3 as a matrix: (X, Y, Z) = CAMERA_TO_ROBOT @ (x, y, z) = (-z, x, -y); det = +1."""
CAMERA_TO_ROBOT.setflags(write=False)


class RetargetConfig(BaseModel):
    """How skeleton frames become robot targets (SPEC section 4; defaults are the thesis's)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    mode: Literal["joints", "ik"]
    """Direct joint remapping ("joints", radians) or the IK flange pose ("ik", mm, ZYZ deg)."""
    arm: Literal["left", "right"] = "left"
    """The operator's arm that drives the robot (anatomical side)."""
    wrist: Literal["continuous", "thesis"] = "continuous"
    """Joints 4 and 5: the continuous wrist of SPEC 4 (`teleop_server.wrist`) or eqs. 4.9-4.12."""
    wrist_singular_deg: FiniteFloat = Field(
        default=DEFAULT_SINGULAR_BAND_DEG, ge=0.0, le=MAX_SINGULAR_BAND_DEG
    )
    """The continuous wrist's singular band: within it of a straight wrist joint 4 holds."""
    hand_length_m: FiniteFloat = Field(default=0.18, gt=0.0)
    """Wrist-to-fingertip length L used with a hand point cloud (thesis 4.2.1 step 5)."""
    axis2_length_m: FiniteFloat = Field(default=0.59, gt=0.0)
    """Comau Smart5 SiX axis 2 length of thesis eq. 4.6."""
    ik_scale_mm_per_m: FiniteFloat = Field(default=1000.0, gt=0.0)
    """Scale of eq. 4.14: metres of the hand to millimetres of the flange."""
    ik_offset_mm: tuple[FiniteFloat, FiniteFloat, FiniteFloat] = (2000.0, 0.0, 1200.0)
    """Offsets of eq. 4.14 added to x, y, z: the robot's working area in front of it."""
    ik_orientation_deg: tuple[FiniteFloat, FiniteFloat, FiniteFloat] = (0.0, 135.0, 0.0)
    """Fixed flange orientation of eq. 4.14, ZYZ Euler phi, theta, psi."""


def to_robot_frame(p_camera: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Camera optical frame to robot-aligned frame (thesis 4.2.3.3): `X = -z, Y = x, Z = -y`.

    Takes one point (3,) or many (..., 3); returns a new float64 array of the same shape.
    """
    points = np.asarray(p_camera, dtype=np.float64)
    if points.ndim == 0 or points.shape[-1] != 3:
        raise RetargetError(f"a point needs 3 coordinates, got shape {points.shape}")
    robot: npt.NDArray[np.float64] = points @ CAMERA_TO_ROBOT.T
    return robot


def to_camera_frame(p_robot: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The inverse of `to_robot_frame`: `x = Y, y = -Z, z = -X`."""
    points = np.asarray(p_robot, dtype=np.float64)
    if points.ndim == 0 or points.shape[-1] != 3:
        raise RetargetError(f"a point needs 3 coordinates, got shape {points.shape}")
    camera: npt.NDArray[np.float64] = points @ CAMERA_TO_ROBOT
    return camera


def _clip_unit(value: float) -> float:
    """acos/asin arguments are clipped to [-1, 1] (SPEC section 4)."""
    return 1.0 if value > 1.0 else -1.0 if value < -1.0 else value


def _robot(p: npt.NDArray[np.float64]) -> Vec3:
    """`to_robot_frame` for one point, as Python floats (the per-frame path)."""
    x, y, z = p.tolist()
    return (-z, x, -y)


def _sub(p: Vec3, q: Vec3) -> Vec3:
    return (p[0] - q[0], p[1] - q[1], p[2] - q[2])


def _norm(v: Vec3) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def joint1_rad(v: Vec3) -> float | None:
    """Eq. 4.3: `q1 = atan2(v_y, v_x)`, `v = hand - neck` (robot-aligned).

    Equal to the thesis's ±acos(v_x / rho) by the sign of v_y. None (hold) when the projection of
    `v` on the XY plane is shorter than `DEGENERATE_NORM_M` (hand above or below the neck).
    """
    if math.hypot(v[0], v[1]) < DEGENERATE_NORM_M:
        return None
    # + 0.0 turns v_y = -0.0 into +0.0: a hand straight behind the neck gives +pi, as eq. 4.3's
    # "y_v >= 0" case does, not atan2's -pi.
    return math.atan2(v[1] + 0.0, v[0])


def joint2_rad(shoulder_line: Vec3, neck_shift: Vec3, axis2_length_m: float) -> float | None:
    """Eqs. 4.4-4.6: joint 2 from the neck's shift since the calibration frame.

    `w` = shoulder line, `a = w_x/|w|`, `b = w_y/|w|`;
    `Rz^-1 = [[b, -a, 0], [a, b, 0], [0, 0, 1]] / (a^2 + b^2)` with the z row left at 1 (eq. 4.5, as
    SPEC states it; only its first row is needed); `s = Rz^-1 (neck - neck_0)`;
    `q2 = pi/2 - acos(s_x / axis2_length)` (eq. 4.6). None (hold) when the horizontal part of `w`
    is shorter than `DEGENERATE_NORM_M` (`a^2 + b^2 = 0`: shoulders one above the other, or
    coincident).
    """
    wx, wy, wz = shoulder_line
    if math.hypot(wx, wy) < DEGENERATE_NORM_M:
        return None
    w_norm = math.sqrt(wx * wx + wy * wy + wz * wz)
    a = wx / w_norm
    b = wy / w_norm
    s_x = (b * neck_shift[0] - a * neck_shift[1]) / (a * a + b * b)  # first row of eq. 4.5
    return HALF_PI - math.acos(_clip_unit(s_x / axis2_length_m))  # eq. 4.6


def elevation_rad(v: Vec3) -> float | None:
    """Eq. 4.7: `phi' = acos(rho / |v|)`, negated when `v_z < 0`, `rho = sqrt(v_x^2 + v_y^2)`.

    The inclination of `v = hand - neck` above the XY plane, in [-pi/2, pi/2]. None (hold) when
    `|v|` is shorter than `DEGENERATE_NORM_M`.
    """
    length = _norm(v)
    if length < DEGENERATE_NORM_M:
        return None
    phi = math.acos(_clip_unit(math.hypot(v[0], v[1]) / length))
    return -phi if v[2] < 0.0 else phi


def joint3_rad(q2_rad: float, elevation: float) -> float:
    """Eq. 4.8: `q3 = q2 - pi/2 - phi'` (joints 2 and 3 turn about parallel axes)."""
    return q2_rad - HALF_PI - elevation


def joint4_rad(quaternion: tuple[float, float, float, float]) -> float:
    """Eqs. 4.9-4.10 from the wrist quaternion (qx, qy, qz, qw) of `hand.wrist_quaternion`.

    `theta_q = asin(-2 (qy qw - qx qz))` (argument clipped),
    `psi_q = atan2(2 (qy qz + qx qw), qx^2 + qy^2 - qz^2 - qw^2)`;
    `q4 = theta_q` if `psi_q >= 0` else `-theta_q`.

    For a unit camera-frame direction d this is `theta_q = -asin(d_x)`,
    `psi_q = atan2(-d_y, -d_z)`; robot-aligned (D = to_robot_frame(d)): `q4 = -asin(D_Y)` when
    `atan2(D_Z, D_X) >= 0` (hand level or pointing up), else `+asin(D_Y)`: the hand's sideways
    angle, its sign switched between a hand pointing up and down (the thesis's two cases).
    """
    qx, qy, qz, qw = quaternion
    theta_q = math.asin(_clip_unit(-2.0 * (qy * qw - qx * qz)))  # eq. 4.9
    # + 0.0 turns a -0.0 numerator into +0.0: psi_q on its boundary is +pi (atan2's own range),
    # not -pi, so the sign test below never depends on the sign of a zero.
    psi_q = math.atan2(2.0 * (qy * qz + qx * qw) + 0.0, qx * qx + qy * qy - qz * qz - qw * qw)
    return theta_q if psi_q >= 0.0 else -theta_q  # eq. 4.10


def joint5_rad(arm: Vec3, shoulder_line: Vec3, hand: Vec3) -> float | None:
    """Eqs. 4.11-4.12: the hand's bend against the arm.

    `a = wrist - shoulder`, `s` = shoulder line, `h = fingertip - wrist`;
    `psi' = acos(a · h / (|a| |h|))` (clipped); `q5 = psi'` if `h · (a × s) >= 0` else `-psi'`.
    None (hold) when `a`, `s` or `h` is shorter than `DEGENERATE_NORM_M`.
    """
    a_len = _norm(arm)
    h_len = _norm(hand)
    if a_len < DEGENERATE_NORM_M or h_len < DEGENERATE_NORM_M:
        return None
    if _norm(shoulder_line) < DEGENERATE_NORM_M:
        return None
    ax, ay, az = arm
    sx, sy, sz = shoulder_line
    hx, hy, hz = hand
    cosine = (ax * hx + ay * hy + az * hz) / (a_len * h_len)
    psi = math.acos(_clip_unit(cosine))  # eq. 4.11
    triple = hx * (ay * sz - az * sy) + hy * (az * sx - ax * sz) + hz * (ax * sy - ay * sx)
    return psi if triple >= 0.0 else -psi  # eq. 4.12


class Retargeter:
    """Skeleton frames to raw (unfiltered) robot targets, one frame at a time.

    `step(frame)` returns 6 values: joint angles q1..q6 in radians (mode "joints") or the flange
    pose x, y, z (mm), phi, theta, psi (deg, ZYZ) (mode "ik"); None for an invalid frame.
    The calibration neck `neck_0` of joint 2 is the neck of the first valid frame since construction
    or `reset()`.
    """

    __slots__ = (
        "_config",
        "_elbow",
        "_fingertip",
        "_hand",
        "_held",
        "_ik",
        "_neck_0",
        "_shoulder",
        "_side",
        "_wrist",
        "_wrist_model",
        "forearm_u",
    )

    def __init__(self, config: RetargetConfig) -> None:
        self._config = config
        side = config.arm
        self._side = side
        self._shoulder = f"{side}_shoulder"
        self._elbow = f"{side}_elbow"
        self._hand = f"{side}_hand"
        self._wrist = f"{side}_wrist"
        self._fingertip = f"{side}_fingertip"
        self._ik = config.mode == "ik"
        self._held = [0.0] * 6
        self._neck_0: Vec3 | None = None
        self._wrist_model: ContinuousWrist | None = None
        if config.wrist == "continuous" and not self._ik:
            self._wrist_model = ContinuousWrist(
                singular_band_rad=math.radians(config.wrist_singular_deg),
                limits=comau_wrist_limits(),
            )
        self.forearm_u: Vec3 | None = None
        """The continuous wrist's `u` of the last valid frame (None: thesis wrist, no wrist
        points, or a degenerate forearm frame): what the wrist error is measured against."""

    @property
    def config(self) -> RetargetConfig:
        return self._config

    @property
    def continuous_wrist(self) -> ContinuousWrist | None:
        """The continuous wrist's state and counters (None with the thesis wrist or in ik mode)."""
        return self._wrist_model

    def reset(self) -> None:
        """Forget the calibration neck and the held values (a new run)."""
        self._held = [0.0] * 6
        self._neck_0 = None
        self.forearm_u = None
        if self._wrist_model is not None:
            self._wrist_model.reset()

    def step(self, frame: SkeletonFrame) -> tuple[float, ...] | None:
        """The raw 6 target values of one frame, or None when the frame is invalid (SPEC 3)."""
        joints = frame.joints
        neck_c = joints.get("neck")
        left_c = joints.get("left_shoulder")
        right_c = joints.get("right_shoulder")
        hand_c = joints.get(self._hand)
        if neck_c is None or left_c is None or right_c is None or hand_c is None:
            return None
        if self._ik:
            return self._ik_target(_robot(hand_c))

        neck = _robot(neck_c)
        hand = _robot(hand_c)
        left = _robot(left_c)
        right = _robot(right_c)
        shoulder = left if self._side == "left" else right
        if self._neck_0 is None:
            self._neck_0 = neck  # the calibration pose (SPEC 4, joint 2)
        held = self._held
        shoulder_line = _sub(left, right)  # SPEC 4: left - right, whichever arm drives
        v = _sub(hand, neck)  # neck to hand, joints 1 and 3

        q1 = joint1_rad(v)
        if q1 is not None:
            held[0] = q1
        q2 = joint2_rad(shoulder_line, _sub(neck, self._neck_0), self._config.axis2_length_m)
        if q2 is not None:
            held[1] = q2
        elevation = elevation_rad(v)
        if elevation is not None:
            held[2] = joint3_rad(held[1], elevation)

        ends = self._wrist_and_fingertip(frame)
        self.forearm_u = None
        if ends is not None:
            wrist_c, fingertip_c = ends
            wrist = (-wrist_c[2], wrist_c[0], -wrist_c[1])
            fingertip = (-fingertip_c[2], fingertip_c[0], -fingertip_c[1])
            arm, hand_vector = _sub(wrist, shoulder), _sub(fingertip, wrist)
            u = self.forearm_u = hand_in_forearm(arm, shoulder_line, hand_vector)
            if self._wrist_model is not None:
                if u is not None:
                    held[3], held[4] = self._wrist_model.step(u)
            else:
                self._thesis_wrist(wrist_c, fingertip_c, arm, shoulder_line, hand_vector)
        held[5] = 0.0  # joint 6 is not remapped (thesis 4.2.3.1)
        return (held[0], held[1], held[2], held[3], held[4], held[5])

    def _thesis_wrist(
        self, wrist_c: Vec3, fingertip_c: Vec3, arm: Vec3, shoulder_line: Vec3, hand: Vec3
    ) -> None:
        """Eqs. 4.9-4.12: joint 4 from the camera-frame wrist quaternion, joint 5 from the
        robot-aligned vectors; each holds on its own when its vectors are degenerate."""
        held = self._held
        quaternion = wrist_quaternion(
            (
                fingertip_c[0] - wrist_c[0],
                fingertip_c[1] - wrist_c[1],
                fingertip_c[2] - wrist_c[2],
            )
        )
        if quaternion is not None:
            held[3] = joint4_rad(quaternion)
        q5 = joint5_rad(arm, shoulder_line, hand)
        if q5 is not None:
            held[4] = q5

    def _wrist_and_fingertip(self, frame: SkeletonFrame) -> tuple[Vec3, Vec3] | None:
        """Camera-frame wrist and fingertip: from the hand cloud when the frame has one and it
        yields a direction (SPEC 4), else the frame's own points; None when neither is there."""
        cloud = frame.hand_points.get(self._side)
        if cloud is not None:
            segment = hand_segment_from_cloud(
                cloud, frame.joints.get(self._elbow), self._config.hand_length_m
            )
            if segment is not None:
                return segment.wrist, segment.fingertip
        wrist = frame.joints.get(self._wrist)
        fingertip = frame.joints.get(self._fingertip)
        if wrist is None or fingertip is None:
            return None
        w = wrist.tolist()
        f = fingertip.tolist()
        return (w[0], w[1], w[2]), (f[0], f[1], f[2])

    def _ik_target(self, p: Vec3) -> tuple[float, ...]:
        """Eq. 4.14: `x = k p_X + 2000`, `y = -k p_Y + 0`, `z = k p_Z + 1200` (mm, k = 1000 mm/m),
        then the fixed ZYZ orientation (0, 135, 0) degrees; scale and offsets from the config.
        In the order of an ``i`` packet's values (``protocol.layouts``, ``X_MM`` … ``PSI_DEG``)."""
        config = self._config
        scale = config.ik_scale_mm_per_m
        off_x, off_y, off_z = config.ik_offset_mm
        phi, theta, psi = config.ik_orientation_deg
        return (scale * p[0] + off_x, -scale * p[1] + off_y, scale * p[2] + off_z, phi, theta, psi)
