"""BVH sources end to end: the bundled recording, mappings, units and the virtual camera."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from teleop_server.errors import SourceError
from teleop_server.skeleton import JOINT_NAMES
from teleop_server.sources import DEFAULT_BVH_PATH, BvhSource, CameraPlacement, open_source
from teleop_server.sources.recordings.bvh import detect_scale_m

Node = tuple[str, tuple[float, float, float], list["Node"]]


def _arm(side: int, prefix: str, hand_chain: list[Node]) -> Node:
    s = "Left" if side > 0 else "Right"
    chain: Node = (f"{prefix}{s}Hand", (side * 25.0, 0.0, 0.0), hand_chain)
    return (
        f"{prefix}{s}Shoulder",
        (side * 3.0, 15.0, 0.0),
        [
            (
                f"{prefix}{s}Arm",
                (side * 15.0, 0.0, 0.0),
                [(f"{prefix}{s}ForeArm", (side * 28.0, 0, 0), [chain])],
            )
        ],
    )


def _leg(side: int, prefix: str) -> Node:
    s = "Left" if side > 0 else "Right"
    return (
        f"{prefix}{s}UpLeg",
        (side * 10.0, -5.0, 0.0),
        [
            (
                f"{prefix}{s}Leg",
                (0, -42.0, 0),
                [(f"{prefix}{s}Foot", (0, -42.0, 0), [("End", (0, -6.0, 12.0), [])])],
            )
        ],
    )


def _cmu_tree() -> Node:
    def hand(side: int) -> list[Node]:
        s = "Left" if side > 0 else "Right"
        tip: Node = (f"{s}HandIndex1", (side * 6.0, 0, 0), [("End", (side * 4.0, 0, 0), [])])
        return [(f"{s}FingerBase", (side * 8.0, 0, 0), [tip])]

    head: Node = (
        "Neck",
        (0, 18.0, 0),
        [("Neck1", (0, 5.0, 0), [("Head", (0, 6.0, 0), [("End", (0, 15.0, 0), [])])])],
    )
    spine1: Node = ("Spine1", (0, 15.0, 0), [head, _arm(1, "", hand(1)), _arm(-1, "", hand(-1))])
    back: Node = ("LowerBack", (0, 2.0, 0), [("Spine", (0, 10.0, 0), [spine1])])
    return (
        "Hips",
        (0, 0, 0),
        [("LHipJoint", (0, 0, 0), [_leg(1, "")]), ("RHipJoint", (0, 0, 0), [_leg(-1, "")]), back],
    )


def _mixamo_tree(prefix: str = "mixamorig:") -> Node:
    def hand(side: int) -> list[Node]:
        s = "Left" if side > 0 else "Right"
        node: Node = (
            f"{prefix}{s}HandMiddle4",
            (side * 3.0, 0, 0),
            [("End", (side * 1.0, 0, 0), [])],
        )
        for k in (3, 2, 1):
            node = (f"{prefix}{s}HandMiddle{k}", (side * 5.0, 0, 0), [node])
        return [node]

    head: Node = (
        f"{prefix}Neck",
        (0, 18.0, 0),
        [
            (
                f"{prefix}Head",
                (0, 11.0, 0),
                [(f"{prefix}HeadTop_End", (0, 18.0, 0), [("End", (0, 1.0, 0), [])])],
            )
        ],
    )
    spine2: Node = (
        f"{prefix}Spine2",
        (0, 10.0, 0),
        [head, _arm(1, prefix, hand(1)), _arm(-1, prefix, hand(-1))],
    )
    spine: Node = (f"{prefix}Spine", (0, 8.0, 0), [(f"{prefix}Spine1", (0, 9.0, 0), [spine2])])
    return (f"{prefix}Hips", (0, 0, 0), [_leg(1, prefix), _leg(-1, prefix), spine])


def _scaled(node: Node, factor: float) -> Node:
    name, offset, children = node
    return (
        name,
        (offset[0] * factor, offset[1] * factor, offset[2] * factor),
        [_scaled(c, factor) for c in children],
    )


def _bvh_text(tree: Node, root_rows: list[tuple[float, ...]]) -> str:
    """Root with 6 channels (position, ZXY rotation), other joints ZXY; other channels zero."""
    lines = ["HIERARCHY"]
    joints = 0

    def emit(node: Node, depth: int, is_root: bool) -> None:
        nonlocal joints
        name, offset, children = node
        pad = "  " * depth
        if name == "End":
            lines.append(f"{pad}End Site")
        else:
            lines.append(f"{pad}{'ROOT' if is_root else 'JOINT'} {name}")
            joints += 1
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}")
        if name != "End":
            position = "Xposition Yposition Zposition " if is_root else ""
            count = 6 if is_root else 3
            lines.append(f"{pad}  CHANNELS {count} {position}Zrotation Xrotation Yrotation")
        for child in children:
            emit(child, depth + 1, False)
        lines.append(f"{pad}}}")

    emit(tree, 0, True)
    lines += ["MOTION", f"Frames: {len(root_rows)}", "Frame Time: 0.0333333"]
    for row in root_rows:
        lines.append(" ".join(f"{v:.6f}" for v in (*row, *[0.0] * (3 * (joints - 1)))))
    return "\n".join(lines) + "\n"


def _write(tmp_path: Path, tree: Node, rows: list[tuple[float, ...]], name: str) -> Path:
    path = tmp_path / name
    path.write_text(_bvh_text(tree, rows))
    return path


STANDING = (0.0, 95.0, 0.0, 0.0, 0.0, 0.0)


# --- the bundled recording -------------------------------------------------------------------


@pytest.fixture(scope="module")
def bundled() -> BvhSource:
    source = open_source(str(DEFAULT_BVH_PATH))
    assert isinstance(source, BvhSource)
    return source


def test_bundled_file_loads_end_to_end(bundled: BvhSource) -> None:
    frames = list(bundled.frames())
    assert len(frames) == 455
    assert bundled.mapping.name == "mocapbank"
    assert bundled.unit == "cm"
    for frame in frames:
        assert set(frame.joints) == set(JOINT_NAMES)
        assert all(np.all(np.isfinite(p)) for p in frame.joints.values())
    times = np.array([f.t_s for f in frames])
    np.testing.assert_allclose(np.diff(times), 1 / 30, atol=1e-5)
    assert times[0] == 0.0


def test_bundled_first_frame_faces_the_camera(bundled: BvhSource) -> None:
    first = next(bundled.frames())
    j = first.joints
    # the performer's left at image right (+x), right at -x
    for part in ("hand", "shoulder", "elbow", "wrist", "hip"):
        assert j[f"left_{part}"][0] > 0.0 > j[f"right_{part}"][0], part
    np.testing.assert_allclose(j["neck"][[0, 2]], [0.0, 2.5], atol=1e-9)
    assert j["torso"][1] == pytest.approx(0.0, abs=1e-9)  # camera at torso height
    assert j["head"][1] < j["neck"][1] < j["torso"][1] < j["left_knee"][1] < j["left_foot"][1]
    shoulder_width_m = np.linalg.norm(j["left_shoulder"] - j["right_shoulder"])
    assert 0.25 < shoulder_width_m < 0.45


def test_bundled_segment_lengths_stay_rigid(bundled: BvhSource) -> None:
    frames = list(bundled.frames())
    for a, b in (("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist")):
        lengths = [np.linalg.norm(f.joints[a] - f.joints[b]) for f in frames]
        assert np.ptp(lengths) < 1e-9
        assert 0.2 < lengths[0] < 0.35
    for f in frames[::50]:
        np.testing.assert_allclose(
            f.joints["left_hand"], 0.5 * (f.joints["left_wrist"] + f.joints["left_fingertip"])
        )


def test_restartable(bundled: BvhSource) -> None:
    a = [f.t_s for f in bundled.frames()]
    assert a == [f.t_s for f in bundled.frames()]


# --- mappings ----------------------------------------------------------------------------------


def test_cmu_layout_maps_to_our_names(tmp_path: Path) -> None:
    source = BvhSource(_write(tmp_path, _cmu_tree(), [STANDING], "cmu.bvh"))
    assert source.mapping.name == "cmu"
    j = next(source.frames()).joints
    assert set(j) == set(JOINT_NAMES)
    assert np.linalg.norm(j["left_shoulder"] - j["left_elbow"]) == pytest.approx(0.28)  # LeftArm
    assert np.linalg.norm(j["left_elbow"] - j["left_wrist"]) == pytest.approx(0.25)
    assert np.linalg.norm(j["left_wrist"] - j["left_fingertip"]) == pytest.approx(0.18)
    assert np.linalg.norm(j["left_knee"] - j["left_foot"]) == pytest.approx(0.42)
    assert j["left_fingertip"][0] > j["left_wrist"][0] > j["left_elbow"][0] > j["left_shoulder"][0]
    assert j["right_fingertip"][0] < j["right_shoulder"][0] < 0.0


def test_mixamo_layout_maps_to_our_names(tmp_path: Path) -> None:
    source = BvhSource(_write(tmp_path, _mixamo_tree(), [STANDING], "mixamo.bvh"))
    assert source.mapping.name == "mixamo"
    j = next(source.frames()).joints
    assert set(j) == set(JOINT_NAMES)
    assert np.linalg.norm(j["left_shoulder"] - j["left_elbow"]) == pytest.approx(0.28)
    # fingertip = HandMiddle4 (5 + 5 + 5 + 3 cm from the wrist), not its End Site
    assert np.linalg.norm(j["left_wrist"] - j["left_fingertip"]) == pytest.approx(0.18)
    # head = middle of Head and HeadTop_End: 9 cm above the Head joint, 20 cm above the neck
    assert j["neck"][1] - j["head"][1] == pytest.approx(0.20)


def test_forced_mapping_that_does_not_fit_is_an_error(tmp_path: Path) -> None:
    path = _write(tmp_path, _cmu_tree(), [STANDING], "cmu.bvh")
    with pytest.raises(SourceError, match="mocapbank lacks"):
        open_source(str(path), bvh_mapping="mocapbank")
    with pytest.raises(SourceError, match="unknown BVH mapping"):
        open_source(str(path), bvh_mapping="kinect")
    assert open_source(str(path), bvh_mapping="cmu").name.startswith("bvh:")


def test_unknown_skeleton_is_an_error(tmp_path: Path) -> None:
    def rename(node: Node) -> Node:
        name, offset, children = node
        return (name if name == "End" else f"bone_{name}", offset, [rename(c) for c in children])

    path = _write(tmp_path, rename(_cmu_tree()), [STANDING], "odd.bvh")
    with pytest.raises(SourceError, match="no joint-name mapping fits") as caught:
        open_source(str(path))
    assert str(path) in str(caught.value)


# --- units and the virtual camera ----------------------------------------------------------------


def _first(source: BvhSource) -> dict[str, np.ndarray]:
    return dict(next(source.frames()).joints)


def test_metres_and_centimetres_give_the_same_points(tmp_path: Path) -> None:
    cm = BvhSource(_write(tmp_path, _cmu_tree(), [STANDING], "cm.bvh"))
    metre_row = (0.0, 0.95, 0.0, 0.0, 0.0, 0.0)
    m = BvhSource(_write(tmp_path, _scaled(_cmu_tree(), 0.01), [metre_row], "m.bvh"))
    assert (cm.unit, m.unit) == ("cm", "m")
    for name, point in _first(cm).items():
        np.testing.assert_allclose(_first(m)[name], point, atol=1e-9)
    forced = BvhSource(_write(tmp_path, _cmu_tree(), [STANDING], "cm.bvh"), scale_m_per_unit=0.02)
    assert forced.unit == "given"
    np.testing.assert_allclose(
        np.linalg.norm(_first(forced)["left_shoulder"] - _first(forced)["left_elbow"]), 0.56
    )


@pytest.mark.parametrize(
    ("height_units", "scale"),
    [(1.7, 1.0), (170.0, 0.01), (66.0, 0.0254), (1750.0, 0.001), (17.0, 0.1)],
)
def test_unit_detection(height_units: float, scale: float) -> None:
    assert detect_scale_m(height_units)[0] == pytest.approx(scale)


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, 180.0, -135.0, 30.0])
def test_camera_is_in_front_of_the_performer_whatever_way_they_face(
    tmp_path: Path, yaw_deg: float
) -> None:
    """Turning and moving the whole performer in the world changes nothing in the camera frame."""
    reference = BvhSource(_write(tmp_path, _cmu_tree(), [STANDING], "ref.bvh"))
    turned_row = (40.0, 95.0, -300.0, 0.0, 0.0, yaw_deg)  # Yrotation = yaw about the vertical
    turned = BvhSource(_write(tmp_path, _cmu_tree(), [turned_row], "turned.bvh"))
    for name, point in _first(reference).items():
        np.testing.assert_allclose(_first(turned)[name], point, atol=1e-9)
    j = _first(turned)
    assert j["left_hand"][0] > 0.0 > j["right_hand"][0]
    np.testing.assert_allclose(j["neck"][[0, 2]], [0.0, 2.5], atol=1e-9)


def test_camera_distance_and_height_are_configurable(tmp_path: Path) -> None:
    path = _write(tmp_path, _cmu_tree(), [STANDING], "cmu.bvh")
    near = _first(BvhSource(path, camera=CameraPlacement(distance_m=1.5, height_m=1.0)))
    assert near["neck"][2] == pytest.approx(1.5)
    # the foot's End Site touches the floor (95 - 5 - 42 - 42 - 6 = 0 cm); Neck at 140 cm
    assert near["neck"][1] == pytest.approx(-(1.40 - 1.0))


def _z_up(node: Node) -> Node:
    """The same skeleton turned +90 deg about X: Y-up becomes Z-up, +Z facing becomes -Y."""
    name, (x, y, z), children = node
    return (name, (x, -z, y), [_z_up(c) for c in children])


def test_z_up_file_gives_the_same_points(tmp_path: Path) -> None:
    reference = BvhSource(_write(tmp_path, _cmu_tree(), [STANDING], "y_up.bvh"))
    z_up = BvhSource(_write(tmp_path, _z_up(_cmu_tree()), [(0, 0, 95.0, 0, 0, 0)], "z_up.bvh"))
    np.testing.assert_array_equal(z_up.up_axis, [0.0, 0.0, 1.0])
    for name, point in _first(reference).items():
        np.testing.assert_allclose(_first(z_up)[name], point, atol=1e-9)


def test_mixamo_names_without_the_prefix_still_map(tmp_path: Path) -> None:
    source = BvhSource(_write(tmp_path, _mixamo_tree(prefix=""), [STANDING], "bare.bvh"))
    assert source.mapping.name == "mixamo"
    j = _first(source)
    assert np.linalg.norm(j["left_wrist"] - j["left_fingertip"]) == pytest.approx(0.18)
