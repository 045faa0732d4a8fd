"""From a skeleton frame to the mode and six values of one packet: retarget, unwrap, filter.

In joints mode the raw joint values are made continuous along time (`ContinuousAngles`, SPEC
section 4) before the filter, so that no filter averages across atan2's jump from +pi to -pi.
In ik mode the values (mm and fixed degrees) go to the filter as they are. The filter is the
moving average of eq. 4.13 unless `filter` says otherwise (`FilterSettings`; the server's default
is the One Euro filter, `teleop_server.config`). The server assigns `seq`. An invalid
frame (SPEC section 3) yields None and enters neither the unwrapping nor the filter.
"""

from __future__ import annotations

from protocol import Mode
from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.filters.continuous import ContinuousAngles
from teleop_server.filters.value_filter import (
    DEFAULT_WINDOW,
    WRIST_VALUES,
    FilterSettings,
    make_filter,
)
from teleop_server.skeleton import SkeletonFrame


def _in_packet_units(settings: FilterSettings, config: RetargetConfig) -> FilterSettings:
    """The filter for the packet's values. The One Euro filter's `beta` is per rad/s of a joint
    in joints mode and per m/s of the operator's hand in ik mode: there the values are the hand's
    position scaled to millimetres (eq. 4.14), so `beta` is divided by that scale. Then the
    filtered IK target is eq. 4.14 of the filtered hand whatever the scale and offsets."""
    if config.mode != "ik" or settings.kind != "one-euro":
        return settings
    # Derived from validated settings: copied, not validated again (the bounds guard typed values).
    beta = settings.one_euro.beta / config.ik_scale_mm_per_m
    return settings.model_copy(
        update={"one_euro": settings.one_euro.model_copy(update={"beta": beta})}
    )


class TargetPipeline:
    """`Retargeter`, `ContinuousAngles` (joints mode) and the filter.

    `filter_window` is the moving average's n (eq. 4.13) when no `filter` is given; `filter`
    chooses another one (`FilterSettings`).
    """

    __slots__ = ("_filter", "_mode", "_retargeter", "_running", "_settings", "_unwrap", "_wrist")

    def __init__(
        self,
        config: RetargetConfig,
        filter_window: int = DEFAULT_WINDOW,
        *,
        filter: FilterSettings | None = None,
    ) -> None:
        self._retargeter = Retargeter(config)
        self._settings = filter or FilterSettings(window=filter_window)
        self._running = _in_packet_units(self._settings, config)
        # Joints 4 and 5 of the continuous wrist have a One Euro group of their own; the thesis
        # wrist's joints, and ik mode's values, take the filter as every value does.
        self._wrist = config.mode == "joints" and config.wrist == "continuous"
        self._filter = make_filter(self._running, wrist_values=WRIST_VALUES if self._wrist else ())
        self._unwrap = ContinuousAngles() if config.mode == "joints" else None
        self._mode = Mode.JOINTS if config.mode == "joints" else Mode.CARTESIAN

    @property
    def mode(self) -> Mode:
        """`Mode.JOINTS` for "joints" (radians), `Mode.CARTESIAN` for "ik" (mm, ZYZ degrees)."""
        return self._mode

    @property
    def config(self) -> RetargetConfig:
        return self._retargeter.config

    @property
    def retargeter(self) -> Retargeter:
        """The retargeter (its last frame's `forearm_u`, its continuous wrist's counters)."""
        return self._retargeter

    @property
    def filter_settings(self) -> FilterSettings:
        """The filter as configured (`beta` per rad/s of a joint or per m/s of the hand)."""
        return self._settings

    @property
    def running_filter(self) -> FilterSettings:
        """The filter as it runs, in the packet's units (ik mode: `beta` per mm/s)."""
        return self._running

    def describe_retargeting(self) -> str:
        """The start line's retargeting: ``robot comau, mode joints, arm left, same heading``,
        and the wrist in joints mode (``, wrist continuous (band 10°)``)."""
        config = self.config
        heading = "mirror" if config.mirror else "same heading"
        line = f"robot comau, mode {config.mode}, arm {config.arm}, {heading}"
        if config.mode != "joints":
            return line
        if config.wrist == "thesis":
            return f"{line}, wrist thesis (eqs. 4.9-4.12)"
        return f"{line}, wrist continuous (band {config.wrist_singular_deg:g}°)"

    def describe_needs(self) -> str:
        """A frame gives values when it has the neck, both shoulders and the driving hand."""
        return f"the neck, both shoulders and the {self.config.arm} hand"

    def summary(self) -> str | None:
        """Nothing for the shutdown log: the server's summary says what was sent."""
        return None

    def describe_filter(self) -> str:
        """The filter that runs, for the server's log (`FilterSettings.describe`)."""
        return self._running.describe(
            "rad" if self._mode is Mode.JOINTS else "mm", wrist=self._wrist
        )

    def reset(self) -> None:
        """A new run: forget the calibration neck, the held values, the unwrapping and the
        filter's history."""
        self._retargeter.reset()
        if self._unwrap is not None:
            self._unwrap.reset()
        self._filter.reset()

    def packets(self, frame: SkeletonFrame) -> tuple[tuple[Mode, tuple[float, ...]], ...]:
        """The frame's one packet, or none for an invalid frame (what the server sends)."""
        result = self.process(frame)
        return () if result is None else (result,)

    def process(self, frame: SkeletonFrame) -> tuple[Mode, tuple[float, ...]] | None:
        """The packet mode and filtered values for one frame; None for an invalid frame."""
        raw = self._retargeter.step(frame)
        if raw is None:
            return None
        if self._unwrap is not None:
            raw = self._unwrap.push(raw)
        return self._mode, self._filter.push(raw, frame.t_s)
