"""The live view: the robot (and the operator) in a browser, from the streams, by viser.

`LiveView` owns a viser server on loopback and one update thread at ``rate_hz`` (30-60 Hz, its
own process: never the client's loop). The robot is the one its description names (``--robot``:
the URDF, the six driven joints). Each update takes the newest state message (the client's
state stream, `protocol.state`), puts the robot's links at its measured joints (forward
kinematics by pybullet, `robot_body.links`) and sends the changed link poses; a text panel shows
the tick, deadline misses, link state, modality, holding/faulted and the override.

A robot with a floating base (the NAO) sends version 2 messages with its floor pose and the
posture commanded: the view stands the robot where the message puts it (the walk, live) and
moves its undriven joints (legs, head, hands) towards the posture at their speeds
(`robot_body.body.LiveBody`; a view that joins while the legs move shows the posture reached). A
stream that does not match the robot (a floor pose for a fixed robot, or none for a walking one)
is said in the text panel.

With the server's packet stream, a translucent second robot shows the operator's target as the
server sent it (joints mode, the NAO's arm angles) and a sphere the flange target (ik mode); with
the server's frame log, the operator's stick figure (driving arm in red) stands in front of the
robot.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from lpc.kit import RobotDescription
from protocol import Mode
from protocol.layouts import POSITION_MM
from protocol.state import StateModality
from robot_body.body import BodyPose, LiveBody
from run_files.frame_tail import FrameLogTail
from skeleton.axes import robot_aligned
from skeleton.bones import bone_segments
from stream_feed.feed import StreamFeed
from visual.urdf_visuals import LinkVisual, read_visuals
from visual.world import RobotWorld

__all__ = ["LiveView", "ViewStats"]

OPERATOR_OFFSET_M = (0.0, 0.0, 1.1)
"""The operator's points are camera-relative; robot-aligned and lifted so the feet are on the
floor, the operator stands in the camera's place, facing the robot."""
GHOST_OPACITY = 0.3
CAMERA_POSITION_M = (3.2, -2.4, 1.9)
CAMERA_LOOK_AT_M = (0.3, 0.0, 0.8)
CAMERA_ROBOT_HEIGHT_M = 1.8
"""The camera above is for a robot this tall (the Comau); a walking robot's is scaled to its
height, around its feet."""
FLOOR_CELL_M = 0.25
WALK_FLOOR_CELL_M = 0.1
TARGET_JOINT_MODES = (Mode.JOINTS, Mode.ARM_ANGLES)
"""Packets whose six values are the driven joints' target (the ghost robot shows them)."""
TEXT_EVERY = 3
"""Refresh the text panel every this many updates (it is for reading, not for motion)."""


def _modality(modality: StateModality) -> str:
    if modality is StateModality.NONE:
        return "none (the robot has no C5G modality)"
    return modality.name


@dataclass(frozen=True, slots=True, kw_only=True)
class ViewStats:
    updates: int
    """Updates that moved the robot to a new state message."""
    iterations: int
    elapsed_s: float
    update_cost_s: float
    """Mean time one update took (forward kinematics plus the scene messages)."""

    @property
    def rate_hz(self) -> float:
        return self.updates / self.elapsed_s if self.elapsed_s > 0 else 0.0


def _rgb(visual: LinkVisual) -> tuple[int, int, int]:
    r, g, b, _ = visual.rgba
    return (round(255 * r), round(255 * g), round(255 * b))


class _Robot:
    """One robot's link frames in the viser scene, posed from a `RobotWorld`."""

    def __init__(self, server: Any, root: str, visuals: list[LinkVisual], opacity: float | None):
        import trimesh

        self.frames: dict[str, Any] = {}
        for index, visual in enumerate(visuals):
            frame = self.frames.get(visual.link)
            if frame is None:
                frame = server.scene.add_frame(f"{root}/{visual.link}", show_axes=False)
                self.frames[visual.link] = frame
            name = f"{root}/{visual.link}/visual_{index}"
            common = {"position": visual.position_m, "wxyz": visual.wxyz, "opacity": opacity}
            if visual.kind == "box":
                server.scene.add_box(name, color=_rgb(visual), dimensions=visual.size_m, **common)
            else:
                mesh = (
                    trimesh.creation.cylinder(radius=visual.size_m[0], height=visual.size_m[1])
                    if visual.kind == "cylinder"
                    else trimesh.creation.icosphere(radius=visual.size_m[0])
                )
                server.scene.add_mesh_simple(
                    name,
                    vertices=np.asarray(mesh.vertices),
                    faces=np.asarray(mesh.faces),
                    color=_rgb(visual),
                    **common,
                )

    def pose(self, world: RobotWorld, body: BodyPose) -> None:
        world.set_body(body)
        for link in world.link_poses():
            frame = self.frames.get(link.name)
            if frame is not None:
                x, y, z, w = link.quaternion_xyzw
                frame.position = link.position_m
                frame.wxyz = (w, x, y, z)


class LiveView:
    """The viser scene and its update thread; `run_for` or `start`/`close`."""

    def __init__(
        self,
        server: Any,
        state: StreamFeed[Any, Any],
        *,
        rate_hz: float,
        description: RobotDescription,
        packets: StreamFeed[Any, Any] | None = None,
        frames: FrameLogTail | None = None,
        arm: str = "left",
    ) -> None:
        self._server = server
        self._state = state
        self._packets = packets
        self._frames = frames
        self._arm = arm
        self._period_s = 1.0 / rate_hz
        self.description = description
        self._world = RobotWorld(description)
        self._body = LiveBody(description)
        self._last_state: Any = None
        visuals = read_visuals(description.urdf_path)
        server.gui.configure_theme(show_logo=False, show_share_button=False)
        server.scene.set_up_direction("+z")
        position, look_at, cell = CAMERA_POSITION_M, CAMERA_LOOK_AT_M, FLOOR_CELL_M
        if self._world.floating:
            scale = self._world.height_m() / CAMERA_ROBOT_HEIGHT_M
            look_at = (0.0, 0.0, CAMERA_LOOK_AT_M[2] * scale)
            px, py, pz = (
                a + (p - b) * scale
                for a, p, b in zip(look_at, CAMERA_POSITION_M, CAMERA_LOOK_AT_M, strict=True)
            )
            position, cell = (px, py, pz), WALK_FLOOR_CELL_M
        server.scene.add_grid("/floor", width=4.0, height=4.0, cell_size=cell)
        server.initial_camera.position = position
        server.initial_camera.look_at = look_at
        self._robot = _Robot(server, "/robot", visuals, None)
        self._ghost = _Robot(server, "/target", visuals, GHOST_OPACITY) if packets else None
        self._text = server.gui.add_markdown("waiting for the client's state stream…")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="view-update", daemon=True)
        self._updates = self._iterations = 0
        self._cost_s = 0.0
        self._started = time.monotonic()
        self._last_tick: int | None = None
        self._last_seq: int | None = None
        self._last_points: object = None

    def start(self) -> LiveView:
        self._started = time.monotonic()
        self._thread.start()
        return self

    def stats(self) -> ViewStats:
        return ViewStats(
            updates=self._updates,
            iterations=self._iterations,
            elapsed_s=time.monotonic() - self._started,
            update_cost_s=self._cost_s / self._updates if self._updates else 0.0,
        )

    def _run(self) -> None:
        next_s = time.monotonic()
        while not self._stop.is_set():
            self.update()
            next_s += self._period_s
            delay = next_s - time.monotonic()
            if delay < 0:  # late: skip the missed updates rather than run a burst
                next_s = time.monotonic()
            self._stop.wait(max(0.0, delay))

    def update(self) -> None:
        """One update: the newest state (if new) to the scene; the text every few updates."""
        self._iterations += 1
        state = self._state.latest
        began = time.perf_counter()
        with self._server.atomic():  # one batch of scene messages per update
            moved = False
            if state is not None and state.tick != self._last_tick:
                moved = True
                self._robot.pose(self._world, self._body.at(state))
                self._last_state = state
                self._last_tick = state.tick
            if self._packets is not None or self._frames is not None:
                self._update_operator()
        if moved:
            self._updates += 1
            self._cost_s += time.perf_counter() - began
        if self._iterations % TEXT_EVERY == 0:
            self._text.content = self._describe(state)

    def _update_operator(self) -> None:
        """The server's newest packet as the translucent target, its frame as the figure."""
        packet = self._packets.latest if self._packets is not None else None
        seq = packet.seq if packet is not None else None
        if packet is not None and seq != self._last_seq:
            if packet.mode in TARGET_JOINT_MODES and self._ghost is not None:
                state = self._last_state
                body = (
                    self._body.at(state, packet.values)
                    if state is not None
                    else BodyPose(driven_rad=packet.values)
                )
                self._ghost.pose(self._world, body)
            elif packet.mode is Mode.CARTESIAN:
                x, y, z = (v / 1000.0 for v in packet.values[POSITION_MM])
                self._server.scene.add_icosphere(
                    "/target/flange", radius=0.05, color=(220, 120, 20), position=(x, y, z)
                )
        points = None
        if self._frames is not None:  # the packet's own frame; the newest one until it is read
            points = self._frames.skeleton(seq) or self._frames.skeleton()
        if points is not None and points is not self._last_points:
            self._draw_skeleton(points)
            self._last_points = points
        self._last_seq = seq

    def _draw_skeleton(self, points: dict[str, tuple[float, float, float]]) -> None:
        def place(p: Any) -> list[float]:
            return [a + b for a, b in zip(robot_aligned(p), OPERATOR_OFFSET_M, strict=True)]

        segments, colors = [], []
        for a, b, driving in bone_segments(points, self._arm):
            segments.append([place(a), place(b)])
            colour = (210, 40, 40) if driving else (80, 80, 90)
            colors.append([colour, colour])
        if segments:
            self._server.scene.add_line_segments(
                "/operator/bones",
                points=np.array(segments, dtype=np.float32),
                colors=np.array(colors, dtype=np.uint8),
                thickness=0.03,
            )

    def _describe(self, state: Any) -> str:
        feed = self._state.stats()
        link = "connected" if feed.connected else f"not connected ({feed.last_error or '…'})"
        lines = [
            f"**client state stream** {self._state.address[0]}:{self._state.address[1]}: {link}"
        ]
        if state is not None:
            flags = [
                name for name, on in (("holding", state.holding), ("faulted", state.faulted)) if on
            ] or ["running"]
            lines += [
                f"- tick **{state.tick}**, applied seq {state.seq}",
                f"- deadline misses **{state.deadline_misses}**",
                f"- server link **{'up' if state.link_up else 'down'}**, {', '.join(flags)}",
                f"- modality **{_modality(state.modality)}**",
                f"- override **{state.override_pct:.0f} %**",
                "- joints (deg) " + " ".join(f"{np.degrees(v):+.1f}" for v in state.measured_rad),
            ]
            lines += self._describe_floor(state)
        if self._packets is not None:
            pf = self._packets.stats()
            lines.append(
                f"- server stream: {'connected' if pf.connected else 'not connected'}, "
                f"{pf.messages} packets"
            )
        if self._frames is not None and self._frames.mirror is not None:
            heading = "mirror" if self._frames.mirror else "same heading"
            lines.append(f"- the robot follows the operator: **{heading}**")
        lines.append(f"- view: {self.stats().rate_hz:.0f} updates/s")
        return "\n".join(lines)

    def _describe_floor(self, state: Any) -> list[str]:
        """The walk's line, or what does not match between the stream and the robot."""
        floor = state.floor
        if floor is None:
            if self._world.floating:
                return [f"- **no floor pose in the stream**: is it {self.description.name}'s?"]
            return []
        if not self._world.floating:
            return [
                f"- **the stream has a floor pose**: {self.description.name} has no floating base"
            ]
        postures = self.description.postures
        names = postures.names if postures is not None else ()
        posture = names[floor.posture] if floor.posture < len(names) else str(floor.posture)
        return [
            f"- base x {floor.x_m:+.3f} m, y {floor.y_m:+.3f} m, "
            f"yaw {np.degrees(floor.yaw_rad):+.1f} deg, posture **{posture}**"
        ]

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._world.close()
