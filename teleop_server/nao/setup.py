"""`teleop-server --robot nao`: the NAO pipeline from the server's configuration."""

from __future__ import annotations

import sys
from pathlib import Path

from teleop_server.config import ServerConfig
from teleop_server.nao.commands import load_commands
from teleop_server.nao.gestures import GestureConfig
from teleop_server.nao.pipeline import NaoPipeline
from teleop_server.nao.spoken import SpokenFeed
from teleop_server.nao.walk import WalkSpeeds

STDIN = "-"


def nao_pipeline(config: ServerConfig) -> NaoPipeline:
    """The pipeline; a commands file is read and checked here, before anything is streamed."""
    spoken: SpokenFeed | None = None
    if config.commands == STDIN:
        spoken = SpokenFeed.from_stream(sys.stdin)
    elif config.commands is not None:
        spoken = SpokenFeed(load_commands(Path(config.commands)))
    return NaoPipeline(
        filter=config.filter_settings,
        gestures=GestureConfig(
            step_threshold_m=config.step_threshold_m,
            turn_threshold_deg=config.turn_threshold_deg,
            crouch_threshold_m=config.crouch_threshold_m,
        ),
        speeds=WalkSpeeds(
            forward_m_s=config.walk_speed_m_s,
            side_m_s=config.side_speed_m_s,
            turn_rad_s=config.turn_speed_rad_s,
        ),
        spoken=spoken,
    )
