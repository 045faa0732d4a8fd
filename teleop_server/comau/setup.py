"""`teleop-server --robot comau`: the Comau's pipeline from the server's configuration.

The configuration is read through `ComauSetup`, the part of it the Comau's retargeting reads
(`teleop_server.config.ServerConfig` is one), so the kit does not import the server's
configuration, which nests the kit's own settings models.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, Protocol

from teleop_server.comau.wrist import WristSettings
from teleop_server.filters.value_filter import FilterSettings

if TYPE_CHECKING:
    from teleop_server.comau.pipeline import TargetPipeline
    from teleop_server.comau.retarget import RetargetConfig

__all__ = ["ComauSetup", "comau_pipeline", "retarget_config"]


class ComauSetup(Protocol):
    """What the Comau's retargeting reads of a configuration (SPEC 4)."""

    @property
    def mode(self) -> Literal["joints", "ik"]: ...
    @property
    def arm(self) -> Literal["left", "right"]: ...
    @property
    def mirror(self) -> bool: ...
    @property
    def shoulder_singular_deg(self) -> float: ...
    @property
    def wrist(self) -> WristSettings: ...
    @property
    def hand_length_m(self) -> float: ...
    @property
    def ik_scale(self) -> float: ...
    @property
    def ik_offset_mm(self) -> tuple[float, float, float]: ...
    @property
    def ik_orientation_deg(self) -> tuple[float, float, float]: ...
    @property
    def filter(self) -> FilterSettings: ...


def retarget_config(config: ComauSetup) -> RetargetConfig:
    """The Comau's retargeting settings (SPEC 4) of a server configuration."""
    from teleop_server.comau.retarget import RetargetConfig

    return RetargetConfig(
        mode=config.mode,
        arm=config.arm,
        mirror=config.mirror,
        shoulder_singular_deg=config.shoulder_singular_deg,
        wrist=config.wrist.kind,
        wrist_singular_deg=config.wrist.singular_deg,
        hand_length_m=config.hand_length_m,
        ik_scale_mm_per_m=config.ik_scale,
        ik_offset_mm=config.ik_offset_mm,
        ik_orientation_deg=config.ik_orientation_deg,
    )


def comau_pipeline(config: ComauSetup, *, filter: FilterSettings | None = None) -> TargetPipeline:
    """The Comau's pipeline (retargeting, continuous angles, the filter; `filter` replaces the
    configuration's: a measurement's unfiltered reference)."""
    from teleop_server.comau.pipeline import TargetPipeline

    return TargetPipeline(retarget_config(config), filter=filter or config.filter)
