"""`teleop-server --robot nao`: the NAO pipeline from the server's configuration."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from teleop_server.nao.commands import load_commands
from teleop_server.nao.pipeline import NaoPipeline
from teleop_server.nao.spoken import SpokenFeed

if TYPE_CHECKING:
    from teleop_server.config import ServerConfig

__all__ = ["STDIN", "nao_pipeline"]

STDIN = "-"


def nao_pipeline(config: ServerConfig) -> NaoPipeline:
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
