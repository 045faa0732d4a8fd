"""Retargeting: direct joint remapping q1..q6 and the IK target (SPEC section 4, thesis 4.2.3).

How the robot follows. The robot stands where the operator stands and faces the camera as the
operator does (**same heading**): the robot's forearm (joint 4's axis) points along the
operator's reach `v = hand - neck`, the flange's z along the hand `h = fingertip - wrist`.
`mirror` reflects it through the robot's XZ plane (as when it faces the operator):
`(-q1, q2, q3, -q4, q5, -q6)` of the same-heading values, the IK target's y negated. The thesis's
equations 4.3 and 4.8 hold in a frame with Y to the operator's right and Z down; in the
robot-aligned frame used here their signs of `alpha` and `phi'` change (SPEC 4).

Frames. Skeleton points arrive in the camera optical frame (x right, y down, z forward). Every
formula below works in the *robot-aligned* frame of thesis 4.2.3.3 (`skeleton.axes`: X towards
the camera, Y to the operator's left, Z up), except the thesis wrist's quaternion of joint 4,
which SPEC and thesis 4.2.1 define in the camera frame.

Driving arm. The left arm drives by default (`RetargetConfig.arm`). `hand`, `shoulder`, `elbow`,
`wrist`, `fingertip` are the driving arm's. The shoulder line of joints 2 and 5 is
`left_shoulder - right_shoulder` whichever arm drives (SPEC section 4: the operator's body
direction), so with the right arm a step towards the camera turns joint 2 the same way.

Holding. `Retargeter.step` returns None for an invalid frame (no neck, a shoulder or the driving
hand); such a frame changes no state. In a valid frame, a joint whose vectors are missing or
degenerate (shorter than `DEGENERATE_NORM_M`) keeps its previous value, 0 before any; joint 1
holds in the shoulder band (the reach near the vertical), joint 4 in the wrist band
(`teleop_server.comau.singular_bands`).

Continuity. These are the raw values of one frame; `teleop_server.filters.continuous` unwraps them
along time before the filter (the pipeline does it).

Wrist. Joints 4 and 5 are the continuous wrist of `teleop_server.comau.wrist` by default (`wrist =
"continuous"`: the flange's z along the hand, in the robot's forearm frame at this frame's
`(q1, q2, q3)`, continuous along time and inside joints 4 and 5's limits); `wrist = "thesis"`
keeps eqs. 4.9-4.12 exactly (`teleop_server.comau.thesis_wrist`).

Ranges of the raw joint values: q1 in [-pi, pi], q2 in [-pi/2, pi/2], q3 in [-pi, pi/2] (not
wrapped), q6 = 0; the thesis wrist's q4 in [-pi/2, pi/2], q5 in [-pi, pi]; the continuous
wrist's inside joints 4 and 5's limits.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from protocol import VALUE_COUNT
from skeleton.axes import robot_aligned
from skeleton.vectors import DEGENERATE_NORM_M, Vec3, clip_unit, norm, sub
from teleop_server.comau.hand import hand_segment_from_cloud
from teleop_server.comau.singular_bands import DEFAULT_SHOULDER_BAND_DEG, MAX_SHOULDER_BAND_DEG
from teleop_server.comau.thesis_wrist import joint4_rad, joint5_rad, wrist_quaternion
from teleop_server.comau.wrist import (
    DEFAULT_SINGULAR_BAND_DEG,
    MAX_SINGULAR_BAND_DEG,
    ContinuousWrist,
    ForearmFrame,
    comau_wrist_limits,
)
from teleop_server.skeleton import SkeletonFrame

HALF_PI = 0.5 * math.pi


class RetargetConfig(BaseModel):
    """How skeleton frames become robot targets (SPEC section 4; defaults are the thesis's)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    mode: Literal["joints", "ik"]
    """Direct joint remapping ("joints", radians) or the IK flange pose ("ik", mm, ZYZ deg)."""
    arm: Literal["left", "right"] = "left"
    """The operator's arm that drives the robot (anatomical side)."""
    mirror: bool = False
    """The robot as the operator's mirror image (SPEC 4); False: the same heading."""
    wrist: Literal["continuous", "thesis"] = "continuous"
    """Joints 4 and 5: the continuous wrist of SPEC 4 (`teleop_server.comau.wrist`) or eqs.
    4.9-4.12."""
    wrist_singular_deg: FiniteFloat = Field(
        default=DEFAULT_SINGULAR_BAND_DEG, ge=0.0, le=MAX_SINGULAR_BAND_DEG
    )
    """The continuous wrist's singular band: within it of a straight wrist joint 4 holds."""
    shoulder_singular_deg: FiniteFloat = Field(
        default=DEFAULT_SHOULDER_BAND_DEG, ge=0.0, le=MAX_SHOULDER_BAND_DEG
    )
    """The shoulder band: within it of the vertical the reach has no azimuth, joint 1 holds."""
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


def joint1_rad(v: Vec3, band_rad: float = 0.0) -> float | None:
    """Eq. 4.3, same heading: `q1 = -atan2(v_y, v_x)`, `v = hand - neck` (robot-aligned).

    Joint 1 turns clockwise for positive angles (ROBOT.md), so the forearm's azimuth is `-q1`.
    None (hold) in the shoulder band, `rho < |v| sin(band)` (`rho = sqrt(v_x^2 + v_y^2)`), and
    when `rho` is shorter than `DEGENERATE_NORM_M` (hand straight above or below the neck).
    """
    rho = math.hypot(v[0], v[1])
    if rho < DEGENERATE_NORM_M or rho < norm(v) * math.sin(band_rad):
        return None
    # + 0.0 turns v_y = -0.0 into +0.0: a hand straight behind the neck gives -pi, the sign the
    # hand just off to the operator's left gives, never depending on the sign of a zero.
    return -math.atan2(v[1] + 0.0, v[0])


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
    return HALF_PI - math.acos(clip_unit(s_x / axis2_length_m))  # eq. 4.6


def elevation_rad(v: Vec3) -> float | None:
    """Eq. 4.7: `phi' = acos(rho / |v|)`, negated when `v_z < 0`, `rho = sqrt(v_x^2 + v_y^2)`.

    The inclination of `v = hand - neck` above the XY plane, in [-pi/2, pi/2]. None (hold) when
    `|v|` is shorter than `DEGENERATE_NORM_M`.
    """
    length = norm(v)
    if length < DEGENERATE_NORM_M:
        return None
    phi = math.acos(clip_unit(math.hypot(v[0], v[1]) / length))
    return -phi if v[2] < 0.0 else phi


def joint3_rad(q2_rad: float, elevation: float) -> float:
    """Eq. 4.8, same heading: `q3 = q2 - pi/2 + phi'`: the forearm's elevation is the reach's,
    whatever joint 2 leans (joints 2 and 3 turn about parallel axes, joint 3 clockwise)."""
    return q2_rad - HALF_PI + elevation


def mirrored(values: tuple[float, ...], ik: bool) -> tuple[float, ...]:
    """The reflection through the robot's XZ plane (SPEC 4, `--mirror`): joints
    `(-q1, q2, q3, -q4, q5, -q6)`; an IK target's y negated (its orientation is fixed)."""
    if ik:
        return (values[0], -values[1], *values[2:])
    q1, q2, q3, q4, q5, q6 = values
    return (-q1, q2, q3, -q4, q5, -q6)


class OperatorArm:
    """The operator's reach and hand of one frame, robot-aligned: what the robot follows and
    what the arm error measures it against (SPEC 4). `reach(frame)` is `v = hand - neck`;
    `hand(frame)` is `h = fingertip - wrist` from the hand cloud when the frame has one that
    yields a direction, else from the frame's own points (None when neither is there)."""

    __slots__ = ("_elbow", "_fingertip", "_hand", "_hand_length_m", "_side", "_wrist")

    def __init__(self, arm: Literal["left", "right"], hand_length_m: float = 0.18) -> None:
        self._side = arm
        self._hand = f"{arm}_hand"
        self._elbow = f"{arm}_elbow"
        self._wrist = f"{arm}_wrist"
        self._fingertip = f"{arm}_fingertip"
        self._hand_length_m = hand_length_m

    def reach(self, frame: SkeletonFrame) -> Vec3 | None:
        neck = frame.joints.get("neck")
        hand = frame.joints.get(self._hand)
        if neck is None or hand is None:
            return None
        return sub(robot_aligned(hand.tolist()), robot_aligned(neck.tolist()))

    def hand(self, frame: SkeletonFrame) -> Vec3 | None:
        ends = self.wrist_and_fingertip(frame)
        if ends is None:
            return None
        return sub(robot_aligned(ends[1]), robot_aligned(ends[0]))

    def wrist_and_fingertip(self, frame: SkeletonFrame) -> tuple[Vec3, Vec3] | None:
        """Camera-frame wrist and fingertip (SPEC 4's hand from a point cloud, or the frame's
        points)."""
        cloud = frame.hand_points.get(self._side)
        if cloud is not None:
            segment = hand_segment_from_cloud(
                cloud, frame.joints.get(self._elbow), self._hand_length_m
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


class Retargeter:
    """Skeleton frames to raw (unfiltered) robot targets, one frame at a time.

    `step(frame)` returns 6 values: joint angles q1..q6 in radians (mode "joints") or the flange
    pose x, y, z (mm), phi, theta, psi (deg, ZYZ) (mode "ik"); None for an invalid frame.
    The calibration neck `neck_0` of joint 2 is the neck of the first valid frame since construction
    or `reset()`.
    """

    __slots__ = (
        "_arm",
        "_config",
        "_forearm",
        "_hand",
        "_held",
        "_ik",
        "_mirror",
        "_neck_0",
        "_shoulder_band_rad",
        "_wrist_model",
    )

    def __init__(self, config: RetargetConfig) -> None:
        self._config = config
        self._arm = OperatorArm(config.arm, config.hand_length_m)
        self._hand = f"{config.arm}_hand"
        self._ik = config.mode == "ik"
        self._mirror = config.mirror
        self._shoulder_band_rad = math.radians(config.shoulder_singular_deg)
        self._held = [0.0] * VALUE_COUNT
        self._neck_0: Vec3 | None = None
        self._wrist_model: ContinuousWrist | None = None
        self._forearm: ForearmFrame | None = None
        if config.wrist == "continuous" and not self._ik:
            self._wrist_model = ContinuousWrist(
                singular_band_rad=math.radians(config.wrist_singular_deg),
                limits=comau_wrist_limits(),
            )
            self._forearm = ForearmFrame.comau()

    @property
    def config(self) -> RetargetConfig:
        return self._config

    @property
    def continuous_wrist(self) -> ContinuousWrist | None:
        """The continuous wrist's state and counters (None with the thesis wrist or in ik mode)."""
        return self._wrist_model

    def reset(self) -> None:
        """Forget the calibration neck and the held values (a new run)."""
        self._held = [0.0] * VALUE_COUNT
        self._neck_0 = None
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
            target = self._ik_target(robot_aligned(hand_c.tolist()))
            return mirrored(target, ik=True) if self._mirror else target

        neck = robot_aligned(neck_c.tolist())
        hand = robot_aligned(hand_c.tolist())
        if self._neck_0 is None:
            self._neck_0 = neck  # the calibration pose (SPEC 4, joint 2)
        held = self._held
        # SPEC 4: left - right, whichever arm drives
        shoulder_line = sub(robot_aligned(left_c.tolist()), robot_aligned(right_c.tolist()))
        v = sub(hand, neck)  # the reach: joints 1 and 3

        q1 = joint1_rad(v, self._shoulder_band_rad)
        if q1 is not None:
            held[0] = q1
        q2 = joint2_rad(shoulder_line, sub(neck, self._neck_0), self._config.axis2_length_m)
        if q2 is not None:
            held[1] = q2
        elevation = elevation_rad(v)
        if elevation is not None:
            held[2] = joint3_rad(held[1], elevation)

        ends = self._arm.wrist_and_fingertip(frame)
        if ends is not None:
            wrist_c, fingertip_c = ends
            wrist, fingertip = robot_aligned(wrist_c), robot_aligned(fingertip_c)
            h = sub(fingertip, wrist)
            if self._wrist_model is not None and self._forearm is not None:
                u = self._forearm.hand_in_forearm(held[0], held[1], held[2], h)
                if u is not None:
                    held[3], held[4] = self._wrist_model.step(u)
            else:
                shoulder_c = left_c if self._config.arm == "left" else right_c
                arm = sub(wrist, robot_aligned(shoulder_c.tolist()))
                self._thesis_wrist(wrist_c, fingertip_c, arm, shoulder_line, h)
        held[5] = 0.0  # joint 6 is not remapped (thesis 4.2.3.1)
        values = (held[0], held[1], held[2], held[3], held[4], held[5])
        return mirrored(values, ik=False) if self._mirror else values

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

    def _ik_target(self, p: Vec3) -> tuple[float, ...]:
        """Eq. 4.14, same heading: `x = k p_X + 2000`, `y = k p_Y + 0`, `z = k p_Z + 1200` (mm,
        k = 1000 mm/m; the thesis's `y = -k p_Y` is its Y-to-the-right frame), then the fixed ZYZ
        orientation (0, 135, 0) degrees; scale and offsets from the config. In the order of an
        ``i`` packet's values (``protocol.layouts``, ``X_MM`` … ``PSI_DEG``)."""
        config = self._config
        scale = config.ik_scale_mm_per_m
        off_x, off_y, off_z = config.ik_offset_mm
        phi, theta, psi = config.ik_orientation_deg
        return (scale * p[0] + off_x, scale * p[1] + off_y, scale * p[2] + off_z, phi, theta, psi)
