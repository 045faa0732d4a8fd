"""The ROS-PC's composition root: a `ServerConfig` becomes the source, the robot's retargeting
pipeline and the server, as `lpc.assemble` builds the LPC from its configuration.

- `retarget_config`: the Comau's retargeting settings of a configuration (`teleop_server.comau`);
- `comau_pipeline`: the Comau's, for the measurement tools that read its values frame by frame;
- `build_pipeline`: the retargeting pipeline of the configuration's robot, chosen from
  `PIPELINES` by its name (each robot's kit's, `teleop_server.robot_kit`: a new robot is its
  kit folder, nothing here);
- `open_frames`: the skeleton source of a recording, the synthetic operator or a camera
  (everything but ROS 2), opened;
- `assemble`: all of it, with the logs, for `teleop-server`.

The measurement tools build their pipelines and sources through the same functions, so what they
measure is what the server runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from run_files.frame_log import FrameLog
from run_files.send_log import SendLog
from teleop_server.comau.setup import comau_pipeline, retarget_config
from teleop_server.config import ServerConfig
from teleop_server.contracts import FramePipeline, LiveSource, Source
from teleop_server.errors import SourceError
from teleop_server.filters.value_filter import FilterSettings
from teleop_server.robot_kit import all_kits
from teleop_server.serving.server import TeleopServer
from teleop_server.serving.settings import ServingSettings

__all__ = [
    "PIPELINES",
    "Assembly",
    "assemble",
    "build_pipeline",
    "comau_pipeline",
    "open_frames",
    "open_source",
    "retarget_config",
    "serving_settings",
    "synthetic_noise_mm",
]


def synthetic_noise_mm(spec: str, noise_mm: float) -> float:
    """`noise_mm` for the synthetic operator, 0 for any other source: the sensor noise a
    measurement asks for applies to the synthetic operator only, as `--noise-mm` does (the other
    sources' points are what was recorded)."""
    from teleop_server.sources.spec import parse_source

    try:
        synthetic = parse_source(spec).kind == "synthetic"
    except SourceError:  # names no source: opening it says what is wrong
        synthetic = False
    return noise_mm if synthetic else 0.0


PIPELINES: Mapping[str, Callable[[ServerConfig], FramePipeline]] = {
    kit.name: kit.pipeline for kit in all_kits()
}
"""Each robot's retargeting pipeline, by the name `ServerConfig.robot` takes: its kit's
(`teleop_server.robot_kit`)."""


def build_pipeline(config: ServerConfig, *, filter: FilterSettings | None = None) -> FramePipeline:
    """The retargeting pipeline of `config.robot`; `filter` replaces the configuration's filter
    (a measurement's unfiltered reference). ValueError (pydantic's ValidationError among them)
    for settings that cannot retarget."""
    if filter is not None:
        config = config.model_copy(update={"filter": filter})
    return PIPELINES[config.robot](config)


def open_frames(config: ServerConfig) -> Source:
    """The configuration's skeleton source (a recording, the synthetic operator, a camera, a
    video or an image folder), opened. SourceError (MediaError for a camera or video) when it
    cannot be."""
    from teleop_server.sources import open_source as open_skeletons
    from teleop_server.sources.vision.pose_source import PoseSettings

    pose = PoseSettings(
        camera=config.camera, rate_hz=config.rate_hz, realtime=config.pace == "realtime"
    )
    return open_skeletons(
        config.source_spec,
        rate_hz=config.rate_hz,
        duration_s=config.duration_s,
        seed=config.seed,
        bvh_mapping=config.bvh_mapping,
        noise_mm=config.noise_mm,
        pose=pose,
        calibrate_s=config.camera.calibrate_s,
    )


def open_source(config: ServerConfig) -> Source | LiveSource:
    """The configuration's source, opened: a ROS 2 topic (its node or session opened here, so
    an endpoint that does not answer fails at start: `Ros2Error`) or `open_frames`. SourceError
    when it cannot be."""
    from teleop_server.sources.ros2.source import Ros2Source

    spec = config.source_spec
    if spec.kind != "ros2":
        return open_frames(config)
    ros2 = config.ros2
    source = Ros2Source(
        spec,
        domain_id=ros2.ros_domain_id,
        transport=ros2.ros,
        discovery_range=None
        if ros2.ros_discovery_range == "system_default"
        else ros2.ros_discovery_range,
        connect=ros2.zenoh_connect,
        listen=ros2.zenoh_listen,
        config_file=ros2.zenoh_config,
    )
    source.open()
    return source


@dataclass(slots=True)
class Assembly:
    """What `teleop-server` runs: the server over its source and pipeline, and the logs it
    writes (closed by `close`)."""

    source: Source | LiveSource
    pipeline: FramePipeline
    server: TeleopServer
    send_log: SendLog | None
    frame_log: FrameLog | None

    def close(self) -> None:
        """The frame source (a camera, the pose model: released while the interpreter still
        runs, not at its exit), then the logs. A ROS 2 source is closed by the server's run."""
        if not isinstance(self.source, LiveSource):
            self.source.close()
        if self.send_log is not None:
            self.send_log.close()
        if self.frame_log is not None:
            self.frame_log.close()


def _reopen(config: ServerConfig, source: Source | LiveSource) -> Callable[[], Source]:
    """How the server opens its source again for `--loop-source`."""
    if not isinstance(source, LiveSource) and source.traits.blocking:
        # A camera or video source starts again by itself: no second estimator to load.
        blocking = source
        return lambda: blocking
    return lambda: open_frames(config)


def serving_settings(config: ServerConfig) -> ServingSettings:
    """The server's part of `config`: where it listens, whom it admits, how it paces."""
    return ServingSettings(
        host=config.host,
        port=config.port,
        allow=config.allow,
        max_clients=config.max_clients,
        wait_clients=config.wait_clients,
        once=config.once,
        pace=config.pace,
        rate_hz=config.rate_hz,
        loop_source=config.loop_source,
        client_queue=config.client_queue,
        sndbuf_bytes=config.sndbuf_bytes,
        tls_cert=config.tls_cert,
        tls_key=config.tls_key,
    )


def assemble(
    config: ServerConfig,
    *,
    loop_name: str = "asyncio",
    pipeline: FramePipeline | None = None,
    source: Source | LiveSource | None = None,
) -> Assembly:
    """The pipeline (first: a bad retargeting setting fails before a camera opens), the source
    and the server of `config`; a `pipeline` or `source` given is used as it is (the CLI builds
    them first, to tell a usage error from a failure). ValueError for settings that cannot
    retarget, SourceError for a source that cannot be opened. `loop_name` is the event loop the
    server will run on, for its start line."""
    if pipeline is None:
        pipeline = build_pipeline(config)
    if source is None:
        source = open_source(config)
    send_log = SendLog(config.send_log) if config.send_log is not None else None
    frame_log = (
        FrameLog(config.frame_log, mirror=config.mirror) if config.frame_log is not None else None
    )
    server = TeleopServer(
        serving_settings(config),
        source=source,
        pipeline=pipeline,
        reopen=_reopen(config, source),
        send_log=send_log,
        frame_log=frame_log,
        loop_name=loop_name,
    )
    return Assembly(source, pipeline, server, send_log, frame_log)
