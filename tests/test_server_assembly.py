"""The ROS-PC's composition root (`teleop_server.assembly`): what it builds from a configuration,
and that it releases what it was given to run."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from teleop_server.assembly import PIPELINES, assemble, build_pipeline
from teleop_server.comau.pipeline import TargetPipeline
from teleop_server.config import ServerConfig
from teleop_server.contracts import RECORDED
from teleop_server.nao.pipeline import NaoPipeline
from teleop_server.skeleton import SkeletonFrame


class _Counted:
    """A frame source that counts its closes."""

    name = "counted"
    traits = RECORDED

    def __init__(self) -> None:
        self.closed = 0

    def frames(self) -> Iterator[SkeletonFrame]:
        return iter(())

    def close(self) -> None:
        self.closed += 1


def test_each_robot_gets_its_own_pipeline_by_name() -> None:
    assert set(PIPELINES) == {"comau", "nao"}
    assert isinstance(build_pipeline(ServerConfig()), TargetPipeline)
    assert isinstance(build_pipeline(ServerConfig(robot="nao")), NaoPipeline)


def test_the_root_closes_the_frame_source_it_assembled() -> None:
    """A camera's pose model is released when the run's parts are closed, while the interpreter
    still runs (at its exit, its threads can abort the process)."""
    source = _Counted()
    parts = assemble(ServerConfig(), source=source)
    assert parts.source is source and parts.server is not None
    parts.close()
    assert source.closed == 1


def test_the_heading_and_the_shoulder_band_reach_the_pipeline_from_the_command_line() -> None:
    from teleop_server.cli import COMMAND_LINE

    default = build_pipeline(COMMAND_LINE.parse([]).config)
    assert isinstance(default, TargetPipeline)
    assert default.config.mirror is False and default.config.shoulder_singular_deg == 10.0
    config = COMMAND_LINE.parse(["--mirror", "--shoulder-singular-deg", "20"]).config
    pipeline = build_pipeline(config)
    assert isinstance(pipeline, TargetPipeline)
    assert pipeline.config.mirror is True and pipeline.config.shoulder_singular_deg == 20.0
    nao = build_pipeline(COMMAND_LINE.parse(["--robot", "nao", "--mirror"]).config)
    assert isinstance(nao, NaoPipeline)


@pytest.mark.parametrize("value", ["nan", "-1", "90", "inf"])
def test_a_bad_shoulder_band_is_a_usage_error_naming_its_flag(
    value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from teleop_server.cli import main

    assert main(["--shoulder-singular-deg", value]) == 2
    err = capsys.readouterr().err
    assert "--shoulder-singular-deg: must be a finite number" in err
    assert len(err.strip().splitlines()) == 1
