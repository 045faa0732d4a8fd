"""`teleop-server --robot comau`: the Comau's pipeline from the server's configuration."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from teleop_server.comau.pipeline import TargetPipeline
    from teleop_server.comau.retarget import RetargetConfig
    from teleop_server.config import ServerConfig
    from teleop_server.filters.value_filter import FilterSettings

__all__ = ["comau_pipeline", "retarget_config"]


def retarget_config(config: ServerConfig) -> RetargetConfig:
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


def comau_pipeline(config: ServerConfig, *, filter: FilterSettings | None = None) -> TargetPipeline:
    """The Comau's pipeline (retargeting, continuous angles, the filter; `filter` replaces the
    configuration's: a measurement's unfiltered reference)."""
    from teleop_server.comau.pipeline import TargetPipeline

    return TargetPipeline(retarget_config(config), filter=filter or config.filter)
