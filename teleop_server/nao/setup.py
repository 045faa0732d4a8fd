"""`teleop-server --robot nao`: the NAO pipeline from the server's configuration.

The configuration is read through `NaoSetup`, the part of it the NAO's retargeting reads
(`teleop_server.config.ServerConfig` is one), so the kit does not import the server's
configuration, which nests the kit's own settings models (`GestureConfig`, `WalkSpeeds`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Protocol

from teleop_server.filters.value_filter import FilterSettings
from teleop_server.nao.commands import load_commands
from teleop_server.nao.gestures import GestureConfig
from teleop_server.nao.pipeline import NaoPipeline
from teleop_server.nao.spoken import SpokenFeed
from teleop_server.nao.walk import WalkSpeeds

__all__ = ["STDIN", "NaoSetup", "nao_pipeline"]

STDIN = "-"


class NaoSetup(Protocol):
    """What the NAO's retargeting reads of a configuration."""

    @property
    def commands(self) -> str | None: ...
    @property
    def filter(self) -> FilterSettings: ...
    @property
    def gestures(self) -> GestureConfig: ...
    @property
    def walk(self) -> WalkSpeeds: ...
    @property
    def mirror(self) -> bool: ...


def nao_pipeline(config: NaoSetup) -> NaoPipeline:
    """The pipeline; a commands file is read and checked here, before anything is streamed."""
    spoken: SpokenFeed | None = None
    if config.commands == STDIN:
        spoken = SpokenFeed.from_stream(sys.stdin)
    elif config.commands is not None:
        spoken = SpokenFeed(load_commands(Path(config.commands)))
    return NaoPipeline(
        filter=config.filter,
        gestures=config.gestures,
        speeds=config.walk,
        spoken=spoken,
        mirror=config.mirror,
    )
