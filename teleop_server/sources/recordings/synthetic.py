"""A synthetic operator: deterministic, smooth, human-like motion for demos and tests.

An adult (1.75 m class proportions) stands `distance_m` in front of the camera, facing it, and over
a cycle of `CYCLE_S` (30 s): swings the arm around the body (hand around the neck horizontally ->
q1), steps towards and away from the camera (neck displacement -> q2), raises and lowers the arm
(elevation -> q3), turns and bends the wrist (wrist -> fingertip direction -> q4, q5), turns the
torso a little and sways. Each motion is one sine of an integer harmonic of the cycle (so the
motion repeats exactly every cycle) with a seeded phase and a seeded +-10 % amplitude; all of them
fade in from the rest pose over the first `RAMP_S` with a C2-smooth envelope, so positions,
velocities and accelerations are continuous from frame 0 on. Frame k is at t = k / rate_hz.

Sensor noise (`noise_mm`, default 0: the frames are then exactly the smooth motion): every
coordinate of every point of every frame gets independent Gaussian noise of that standard
deviation, as a depth sensor's skeleton tracker gives, from a generator seeded by the operator's
seed (its own stream: the motion is the same with and without noise). `frame_at` gives the
noise-free pose.

Geometry is computed in an operator frame (f: towards the camera, l: the operator's left, u: up;
origin on the floor under the neck at rest) and turned into the camera optical frame:
`x = l, y = camera_height - u, z = distance - f`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from teleop_server.contracts import RECORDED
from teleop_server.errors import SourceError
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.recordings.virtual_camera import DEFAULT_CAMERA_DISTANCE_M

FloatArray = npt.NDArray[np.float64]

CYCLE_S = 30.0
"""Every motion repeats with this period (integer harmonics of it)."""
RAMP_S = 2.0
"""Fade-in from the rest pose, so frame 0 is the calibration pose (neck_0 of joint 2)."""
AMPLITUDE_JITTER = 0.1
"""Seeded relative spread of each amplitude: seeds differ, every seed still sweeps the ranges."""
DEFAULT_CAMERA_HEIGHT_M = 1.20
"""At chest height, like the virtual camera of BVH sources (the torso point's height)."""

# Body proportions of an adult of about 1.75 m (metres; heights above the floor).
NECK_HEIGHT_M = 1.45
HEAD_HEIGHT_M = 1.64
TORSO_HEIGHT_M = 1.20
SHOULDER_HEIGHT_M = 1.42
SHOULDER_HALF_WIDTH_M = 0.19
HIP_HEIGHT_M = 0.95
HIP_HALF_WIDTH_M = 0.10
FOOT_HEIGHT_M = 0.08
FOOT_HALF_WIDTH_M = 0.12
UPPER_ARM_M = 0.30
FOREARM_M = 0.26
HAND_LENGTH_M = 0.18
"""Wrist to middle fingertip; the hand point is its middle (thesis 4.2.1)."""

FOREARM_AZIMUTH_RAD = math.radians(10.0)
"""The forearm points a little more outward than the upper arm (a relaxed elbow)."""
FOREARM_MAX_ELEVATION_RAD = math.radians(80.0)
"""Soft limit keeping the forearm off the vertical, where the wrist's bend plane is undefined."""
KNEE_FORWARD_M = 0.03
"""Knees slightly bent forward of the hip-foot line."""
BLOCK_FRAMES = 16
"""Frames computed at once (numpy over time). A block's cost is mostly fixed (0.35-0.4 ms of CPU
measured on a busy 2-core machine): 16 frames amortise it to about 25 µs a frame, and computing a
block still fits inside one 1 kHz frame period."""

_UP = np.array([0.0, 0.0, 1.0])
NOISE_STREAM = 0x6E6F697365
"""Second word of the noise generator's seed: a stream apart from the motion's draws."""


@dataclass(frozen=True, slots=True, kw_only=True)
class _Sine:
    """centre + amplitude * sin(2 pi harmonic t / CYCLE_S + phase) (angles in degrees or m)."""

    centre: float
    amplitude: float
    harmonic: int

    def draw(self, rng: np.random.Generator) -> tuple[float, float, float, float]:
        """(centre, amplitude, angular frequency rad/s, phase) for one seeded operator."""
        spread = rng.uniform(1.0 - AMPLITUDE_JITTER, 1.0 + AMPLITUDE_JITTER)
        omega = 2.0 * math.pi * self.harmonic / CYCLE_S
        return self.centre, self.amplitude * spread, omega, rng.uniform(0.0, 2.0 * math.pi)


_BODY_MOTION = {
    "step_m": _Sine(centre=0.0, amplitude=0.35, harmonic=2),
    "sway_m": _Sine(centre=0.0, amplitude=0.03, harmonic=3),
    "yaw_deg": _Sine(centre=0.0, amplitude=15.0, harmonic=1),
}
_ARM_MOTION = {
    "azimuth_deg": _Sine(centre=50.0, amplitude=90.0, harmonic=1),
    "elevation_deg": _Sine(centre=-15.0, amplitude=55.0, harmonic=3),
    "elbow_deg": _Sine(centre=30.0, amplitude=20.0, harmonic=6),
    "wrist_bend_deg": _Sine(centre=0.0, amplitude=55.0, harmonic=4),
    "wrist_roll_deg": _Sine(centre=0.0, amplitude=120.0, harmonic=5),
}


def envelope(t_s: FloatArray) -> FloatArray:
    """0 at t = 0 rising to 1 at RAMP_S (quintic smootherstep: C2-continuous)."""
    x = np.clip(t_s / RAMP_S, 0.0, 1.0)
    result: FloatArray = x * x * x * (x * (6.0 * x - 15.0) + 10.0)
    return result


@dataclass(frozen=True, slots=True, kw_only=True)
class SyntheticConfig:
    """The synthetic operator's parameters: frame rate, length, seed and where the camera is."""

    rate_hz: float = 30.0
    duration_s: float | None = None
    """None: run forever."""
    seed: int = 0
    noise_mm: float = 0.0
    """Standard deviation of the Gaussian noise on each coordinate of each point (mm)."""
    distance_m: float = DEFAULT_CAMERA_DISTANCE_M
    camera_height_m: float = DEFAULT_CAMERA_HEIGHT_M

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0.0):
            raise SourceError(f"rate_hz must be positive, got {self.rate_hz}")
        if self.duration_s is not None and not (
            math.isfinite(self.duration_s) and self.duration_s >= 0.0
        ):
            raise SourceError(f"duration_s must be >= 0, got {self.duration_s}")
        if not (math.isfinite(self.noise_mm) and self.noise_mm >= 0.0):
            raise SourceError(f"noise_mm must be >= 0, got {self.noise_mm}")
        if not (math.isfinite(self.distance_m) and self.distance_m > 0.0):
            raise SourceError(f"distance_m must be positive, got {self.distance_m}")
        if not math.isfinite(self.camera_height_m):
            raise SourceError(f"camera_height_m must be finite, got {self.camera_height_m}")

    @property
    def frame_count(self) -> int | None:
        return None if self.duration_s is None else round(self.duration_s * self.rate_hz)


_SIDE_SIGNS = np.array([1.0, -1.0])
"""Axis 1 of the arm arrays: the left side (+l), then the right side (-l)."""
_ARM_KEYS = tuple(_ARM_MOTION)
_TRUNK_NAMES = ("neck", "head", "torso", "left_hip", "right_hip", "left_shoulder", "right_shoulder")
_TRUNK_TABLE = np.array(
    [
        # forward, lateral (towards the left), height: the trunk in the operator's body frame
        (0.0, 0.0, NECK_HEIGHT_M),
        (0.02, 0.0, HEAD_HEIGHT_M),
        (0.0, 0.0, TORSO_HEIGHT_M),
        (0.0, HIP_HALF_WIDTH_M, HIP_HEIGHT_M),
        (0.0, -HIP_HALF_WIDTH_M, HIP_HEIGHT_M),
        (0.0, SHOULDER_HALF_WIDTH_M, SHOULDER_HEIGHT_M),
        (0.0, -SHOULDER_HALF_WIDTH_M, SHOULDER_HEIGHT_M),
    ]
)
_SIDED_NAMES = ("knee", "foot", "elbow", "wrist", "hand", "fingertip")
_CAMERA_AXES = [1, 2, 0]
"""Camera (x, y, z) = (l, height - u, distance - f): the operator-frame columns to take."""
_CAMERA_SIGNS = np.array([1.0, -1.0, -1.0])


def _last(values: FloatArray) -> FloatArray:
    return values[..., np.newaxis]


def _direction(
    azimuth_rad: FloatArray, elevation_rad: FloatArray, forward: FloatArray, side: FloatArray
) -> FloatArray:
    """Unit vectors (N, 2, 3): azimuth from `forward` towards `side`, elevation above horizontal."""
    horizontal = _last(np.cos(azimuth_rad)) * forward + _last(np.sin(azimuth_rad)) * side
    result: FloatArray = (
        _last(np.cos(elevation_rad)) * horizontal + _last(np.sin(elevation_rad)) * _UP
    )
    return result


def _soft_limit(angle_rad: FloatArray, limit_rad: float) -> FloatArray:
    """`limit * tanh(angle / limit)`: below the limit, and as smooth as its input."""
    result: FloatArray = limit_rad * np.tanh(angle_rad / limit_rad)
    return result


class SyntheticSource:
    """The synthetic operator; `frames()` restarts at t = 0 with the same motion."""

    traits = RECORDED

    def close(self) -> None:
        """Nothing to release: the frames are computed or were read at open."""

    def __init__(self, config: SyntheticConfig | None = None) -> None:
        self.config = config or SyntheticConfig()
        noise = f", noise {self.config.noise_mm:g} mm" if self.config.noise_mm > 0.0 else ""
        self.name = f"synthetic(seed={self.config.seed}, {self.config.rate_hz:g} Hz{noise})"
        rng = np.random.default_rng(self.config.seed)
        draws = [sine.draw(rng) for sine in _BODY_MOTION.values()]
        for _side in ("left", "right"):
            draws += [sine.draw(rng) for sine in _ARM_MOTION.values()]
        # columns: body motions, then the arm motions of the left and of the right side
        self._centre, self._amplitude, self._omega, self._phase = (
            np.array(column) for column in zip(*draws, strict=True)
        )
        self.joint_names: tuple[str, ...] = _TRUNK_NAMES + tuple(
            f"{side}_{name}" for name in _SIDED_NAMES for side in ("left", "right")
        )

    def motions(self, t_s: FloatArray) -> dict[str, FloatArray]:
        """The motion values (degrees, metres) at the times `t_s` (N,): body (N,), arms (N, 2)."""
        values = self._centre + _last(envelope(t_s)) * self._amplitude * np.sin(
            _last(t_s) * self._omega + self._phase
        )
        body_count = len(_BODY_MOTION)
        result = {key: values[:, i] for i, key in enumerate(_BODY_MOTION)}
        arms = values[:, body_count:].reshape(len(t_s), 2, len(_ARM_KEYS))
        result.update({key: arms[:, :, i] for i, key in enumerate(_ARM_KEYS)})
        return result

    def points(self, t_s: FloatArray) -> FloatArray:
        """Every joint (`joint_names` order) at the times `t_s` (N,): (N, J, 3), operator frame."""
        m = self.motions(t_s)
        yaw = np.radians(m["yaw_deg"])
        zeros = np.zeros_like(yaw)
        forward = np.stack([np.cos(yaw), np.sin(yaw), zeros], axis=1)[:, np.newaxis]
        left = np.stack([-np.sin(yaw), np.cos(yaw), zeros], axis=1)[:, np.newaxis]
        base = np.stack([m["step_m"], m["sway_m"], zeros], axis=1)[:, np.newaxis]
        trunk = (
            base
            + _last(_TRUNK_TABLE[:, 0]) * forward
            + _last(_TRUNK_TABLE[:, 1]) * left
            + _last(_TRUNK_TABLE[:, 2]) * _UP
        )
        hips, shoulders = trunk[:, 3:5], trunk[:, 5:7]
        # the left foot leads in the direction of the step, the right one trails
        foot_forward = _last(_SIDE_SIGNS * 0.5 * _last(m["step_m"]))
        feet = base + foot_forward * forward + _last(_SIDE_SIGNS * FOOT_HALF_WIDTH_M) * left
        feet = feet + FOOT_HEIGHT_M * _UP
        knees = 0.5 * (hips + feet) + KNEE_FORWARD_M * forward

        outward = _last(_SIDE_SIGNS) * left
        azimuth, elevation = np.radians(m["azimuth_deg"]), np.radians(m["elevation_deg"])
        elbows = shoulders + UPPER_ARM_M * _direction(azimuth, elevation, forward, outward)
        fore = _direction(
            azimuth + FOREARM_AZIMUTH_RAD,
            _soft_limit(elevation + np.radians(m["elbow_deg"]), FOREARM_MAX_ELEVATION_RAD),
            forward,
            outward,
        )
        wrists = elbows + FOREARM_M * fore
        normal = _UP - _last(fore @ _UP) * fore
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        binormal = np.cross(fore, normal)
        bend, roll = np.radians(m["wrist_bend_deg"]), np.radians(m["wrist_roll_deg"])
        hand_dir = _last(np.cos(bend)) * fore + _last(np.sin(bend)) * (
            _last(np.cos(roll)) * normal + _last(np.sin(roll)) * binormal
        )
        hands = wrists + 0.5 * HAND_LENGTH_M * hand_dir
        fingertips = wrists + HAND_LENGTH_M * hand_dir
        result: FloatArray = np.concatenate(
            [trunk, knees, feet, elbows, wrists, hands, fingertips], axis=1
        )
        return result

    def camera_points(self, t_s: FloatArray) -> FloatArray:
        """Every joint (`joint_names` order) at the times `t_s`, camera optical frame (N, J, 3)."""
        offset = np.array([0.0, self.config.camera_height_m, self.config.distance_m])
        result: FloatArray = self.points(t_s)[..., _CAMERA_AXES] * _CAMERA_SIGNS + offset
        return result

    def frame_at(self, t_s: float) -> SkeletonFrame:
        """The pose at `t_s`, without the sensor noise."""
        points = self.camera_points(np.array([float(t_s)]))[0]
        return SkeletonFrame(t_s=t_s, joints=dict(zip(self.joint_names, points, strict=True)))

    def frames(self) -> Iterator[SkeletonFrame]:
        count = self.config.frame_count
        sigma_m = self.config.noise_mm / 1000.0
        noise = np.random.default_rng([self.config.seed, NOISE_STREAM])
        start = 0
        while count is None or start < count:
            stop = start + BLOCK_FRAMES if count is None else min(start + BLOCK_FRAMES, count)
            times = [k / self.config.rate_hz for k in range(start, stop)]
            points = self.camera_points(np.array(times))
            if sigma_m > 0.0:
                points += noise.normal(0.0, sigma_m, points.shape)
            for t_s, frame_points in zip(times, points, strict=True):
                yield SkeletonFrame(
                    t_s=t_s, joints=dict(zip(self.joint_names, frame_points, strict=True))
                )
            start = stop
