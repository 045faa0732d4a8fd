"""A synthetic operator: deterministic, smooth, human-like motion for demos and tests.

An adult (1.75 m class proportions) stands `distance_m` in front of the camera, facing it, and over
a `cycle_s` (30 s) cycle: swings the arm around the body (hand around the neck horizontally ->
q1), steps towards and away from the camera (neck displacement -> q2), raises and lowers the arm
(elevation -> q3), turns and bends the wrist (wrist -> fingertip direction -> q4, q5), turns the
torso a little and sways. Each motion is one sine of an integer harmonic of the cycle (so the
motion repeats exactly every cycle) with a seeded phase and a seeded +-10 % amplitude; all of them
fade in from the rest pose over the first `RAMP_S` with a C2-smooth envelope, so positions,
velocities and accelerations are continuous from frame 0 on. Frame k is at t = k / rate_hz.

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

from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.camera import DEFAULT_CAMERA_DISTANCE_M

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
BLOCK_FRAMES = 64
"""Frames computed at once (numpy over time); small enough to start streaming at once."""

_UP = np.array([0.0, 0.0, 1.0])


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
    rate_hz: float = 30.0
    duration_s: float | None = None
    """None: run forever."""
    seed: int = 0
    distance_m: float = DEFAULT_CAMERA_DISTANCE_M
    camera_height_m: float = DEFAULT_CAMERA_HEIGHT_M

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0.0):
            raise ValueError(f"rate_hz must be positive, got {self.rate_hz}")
        if self.duration_s is not None and not (
            math.isfinite(self.duration_s) and self.duration_s >= 0.0
        ):
            raise ValueError(f"duration_s must be >= 0, got {self.duration_s}")
        if not (math.isfinite(self.distance_m) and self.distance_m > 0.0):
            raise ValueError(f"distance_m must be positive, got {self.distance_m}")

    @property
    def frame_count(self) -> int | None:
        return None if self.duration_s is None else round(self.duration_s * self.rate_hz)


def _column(values: FloatArray) -> FloatArray:
    return values[:, np.newaxis]


def _direction(
    azimuth_rad: FloatArray, elevation_rad: FloatArray, forward: FloatArray, side: FloatArray
) -> FloatArray:
    """Unit vectors (N, 3): azimuth from `forward` towards `side`, elevation above horizontal."""
    horizontal = _column(np.cos(azimuth_rad)) * forward + _column(np.sin(azimuth_rad)) * side
    result: FloatArray = (
        _column(np.cos(elevation_rad)) * horizontal + _column(np.sin(elevation_rad)) * _UP
    )
    return result


def _soft_limit(angle_rad: FloatArray, limit_rad: float) -> FloatArray:
    """`limit * tanh(angle / limit)`: below the limit, and as smooth as its input."""
    result: FloatArray = limit_rad * np.tanh(angle_rad / limit_rad)
    return result


class SyntheticSource:
    """The synthetic operator; `frames()` restarts at t = 0 with the same motion."""

    def __init__(self, config: SyntheticConfig | None = None) -> None:
        self.config = config or SyntheticConfig()
        self.name = f"synthetic(seed={self.config.seed}, {self.config.rate_hz:g} Hz)"
        rng = np.random.default_rng(self.config.seed)
        self._body = {key: sine.draw(rng) for key, sine in _BODY_MOTION.items()}
        self._arms = {
            side: {key: sine.draw(rng) for key, sine in _ARM_MOTION.items()}
            for side in ("left", "right")
        }

    @staticmethod
    def _value(
        params: tuple[float, float, float, float], t_s: FloatArray, env: FloatArray
    ) -> FloatArray:
        centre, amplitude, omega, phase = params
        result: FloatArray = centre + env * amplitude * np.sin(omega * t_s + phase)
        return result

    def points(self, t_s: FloatArray) -> dict[str, FloatArray]:
        """Every joint at the times `t_s` (N,): (N, 3) arrays, operator frame (f, l, u), metres."""
        env = envelope(t_s)
        body = {key: self._value(p, t_s, env) for key, p in self._body.items()}
        yaw = np.radians(body["yaw_deg"])
        zeros = np.zeros_like(yaw)
        forward = np.stack([np.cos(yaw), np.sin(yaw), zeros], axis=1)
        left = np.stack([-np.sin(yaw), np.cos(yaw), zeros], axis=1)
        base = np.stack([body["step_m"], body["sway_m"], zeros], axis=1)

        def at(f: FloatArray | float, lateral: float, height: float) -> FloatArray:
            f_column = _column(f) if isinstance(f, np.ndarray) else f
            result: FloatArray = base + f_column * forward + lateral * left + height * _UP
            return result

        points = {
            "neck": at(0.0, 0.0, NECK_HEIGHT_M),
            "head": at(0.02, 0.0, HEAD_HEIGHT_M),
            "torso": at(0.0, 0.0, TORSO_HEIGHT_M),
        }
        for side, sign in (("left", 1.0), ("right", -1.0)):
            hip = at(0.0, sign * HIP_HALF_WIDTH_M, HIP_HEIGHT_M)
            # the left foot leads in the direction of the step, the right one trails
            foot = at(sign * 0.5 * body["step_m"], sign * FOOT_HALF_WIDTH_M, FOOT_HEIGHT_M)
            points[f"{side}_hip"] = hip
            points[f"{side}_knee"] = 0.5 * (hip + foot) + KNEE_FORWARD_M * forward
            points[f"{side}_foot"] = foot
            shoulder = at(0.0, sign * SHOULDER_HALF_WIDTH_M, SHOULDER_HEIGHT_M)
            points.update(self._arm(side, shoulder, forward, sign * left, t_s, env))
        return points

    def _arm(
        self,
        side: str,
        shoulder: FloatArray,
        forward: FloatArray,
        outward: FloatArray,
        t_s: FloatArray,
        env: FloatArray,
    ) -> dict[str, FloatArray]:
        arm = {key: np.radians(self._value(p, t_s, env)) for key, p in self._arms[side].items()}
        azimuth, elevation = arm["azimuth_deg"], arm["elevation_deg"]
        upper = _direction(azimuth, elevation, forward, outward)
        elbow = shoulder + UPPER_ARM_M * upper
        fore = _direction(
            azimuth + FOREARM_AZIMUTH_RAD,
            _soft_limit(elevation + arm["elbow_deg"], FOREARM_MAX_ELEVATION_RAD),
            forward,
            outward,
        )
        wrist = elbow + FOREARM_M * fore
        normal = _UP - _column(fore @ _UP) * fore
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        binormal = np.cross(fore, normal)
        bend, roll = arm["wrist_bend_deg"], arm["wrist_roll_deg"]
        hand_dir = _column(np.cos(bend)) * fore + _column(np.sin(bend)) * (
            _column(np.cos(roll)) * normal + _column(np.sin(roll)) * binormal
        )
        return {
            f"{side}_shoulder": shoulder,
            f"{side}_elbow": elbow,
            f"{side}_wrist": wrist,
            f"{side}_hand": wrist + 0.5 * HAND_LENGTH_M * hand_dir,
            f"{side}_fingertip": wrist + HAND_LENGTH_M * hand_dir,
        }

    def camera_points(self, t_s: FloatArray) -> dict[str, FloatArray]:
        """Every joint at the times `t_s` in the camera optical frame, (N, 3) arrays."""
        distance, height = self.config.distance_m, self.config.camera_height_m
        return {
            name: np.stack([p[:, 1], height - p[:, 2], distance - p[:, 0]], axis=1)
            for name, p in self.points(t_s).items()
        }

    def frame_at(self, t_s: float) -> SkeletonFrame:
        points = self.camera_points(np.array([float(t_s)]))
        return SkeletonFrame(t_s=t_s, joints={name: p[0] for name, p in points.items()})

    def frames(self) -> Iterator[SkeletonFrame]:
        count = self.config.frame_count
        start = 0
        while count is None or start < count:
            stop = start + BLOCK_FRAMES if count is None else min(start + BLOCK_FRAMES, count)
            times = [k / self.config.rate_hz for k in range(start, stop)]
            points = self.camera_points(np.array(times))
            for i, t_s in enumerate(times):
                yield SkeletonFrame(t_s=t_s, joints={name: p[i] for name, p in points.items()})
            start = stop
