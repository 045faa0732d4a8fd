"""Make the bundled `nao.urdf` from qibullet's (``python -m nao_client.robots.urdf_from_qibullet
QIBULLET_NAO_URDF OUT``).

qibullet (Apache-2.0, SoftBank Robotics Europe) ships ``qibullet/robot_data/nao.urdf`` inside its
PyPI wheel (``pip download --no-deps qibullet``, unzip). Its meshes come encrypted, under a separate
licence, and are not used: every mesh visual and collision is removed, and each link is drawn
with primitives instead (a box torso, a sphere head, box feet, sphere hands, a cylinder from each
limb link to its child joint). Links, joints, axes, limits and inertials are kept exactly: NAO's
42 revolute joints. Transmission and Gazebo elements are dropped (pybullet ignores them).
"""

from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

BODY_RGBA = "0.92 0.92 0.90 1"
ARM_RGBA = "1.0 0.42 0.04 1"
"""NAO's white shell; the driven arms in its orange, so they read at a glance."""

LIMB_RADIUS_M = {"arm": 0.022, "leg": 0.03, "other": 0.015}
SHAPES: dict[str, tuple[str, str, str]] = {
    # link: (geometry, origin xyz, material)
    "torso": ('<box size="0.08 0.14 0.2"/>', "0 0 0.01", "body"),
    "Head": ('<sphere radius="0.06"/>', "0 0 0.055", "body"),
    "l_ankle": ('<box size="0.16 0.08 0.015"/>', "0.02 0 -0.0376", "body"),
    "r_ankle": ('<box size="0.16 0.08 0.015"/>', "0.02 0 -0.0376", "body"),
    "l_wrist": ('<sphere radius="0.025"/>', "0.04 0 0", "arm"),
    "r_wrist": ('<sphere radius="0.025"/>', "0.04 0 0", "arm"),
}
MIN_SEGMENT_M = 0.005


def _xyz(text: str | None) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in (text or "0 0 0").split())
    return x, y, z


def _limb(link: str) -> str:
    if any(part in link for part in ("Shoulder", "Bicep", "Elbow", "ForeArm")):
        return "arm"
    if any(part in link for part in ("Thigh", "Tibia", "Hip", "Pelvis")):
        return "leg"
    return "other"


def _cylinder(d: tuple[float, float, float], radius_m: float) -> tuple[str, str, str]:
    length = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    yaw = math.atan2(d[1], d[0])
    centre = " ".join(f"{c / 2:.6g}" for c in d)
    return (
        f'<cylinder radius="{radius_m:g}" length="{length:.6g}"/>',
        centre,
        f"0 {pitch:.6g} {yaw:.6g}",
    )


def _visual(geometry: str, xyz: str, rpy: str, material: str) -> ET.Element:
    return ET.fromstring(
        f'<visual><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geometry}</geometry>'
        f'<material name="{material}"/></visual>'
    )


def strip(source: Path, target: Path) -> None:
    tree = ET.parse(source)
    robot = tree.getroot()
    for tag in ("transmission", "gazebo", "material"):
        for element in robot.findall(tag):
            robot.remove(element)
    for name, rgba in (("body", BODY_RGBA), ("arm", ARM_RGBA)):
        robot.insert(0, ET.fromstring(f'<material name="{name}"><color rgba="{rgba}"/></material>'))
    links = {link.get("name", ""): link for link in robot.findall("link")}
    for link in links.values():
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    for name, (geometry, xyz, material) in SHAPES.items():
        links[name].append(_visual(geometry, xyz, "0 0 0", material))
    for joint in robot.findall("joint"):
        child = joint.find("child")
        parent = joint.find("parent")
        origin = joint.find("origin")
        if joint.get("type") != "revolute" or child is None or parent is None:
            continue
        if any(part in child.get("link", "") for part in ("Finger", "Thumb")):
            continue
        d = _xyz(origin.get("xyz") if origin is not None else None)
        if math.sqrt(sum(c * c for c in d)) < MIN_SEGMENT_M:
            continue
        owner = parent.get("link", "")
        kind = _limb(owner)
        geometry, xyz, rpy = _cylinder(d, LIMB_RADIUS_M[kind])
        links[owner].append(_visual(geometry, xyz, rpy, "arm" if kind == "arm" else "body"))
    ET.indent(tree)
    header = (
        '<?xml version="1.0" ?>\n<!-- NAO H25 V5 from qibullet 1.4.6\'s robot_data/nao.urdf '
        "(Apache-2.0, SoftBank Robotics Europe), meshes removed and links drawn with primitives "
        "by nao_client/robots/urdf_from_qibullet.py. -->\n"
    )
    target.write_text(header + ET.tostring(robot, encoding="unicode") + "\n", encoding="utf-8")


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2:
        print("usage: python -m nao_client.robots.urdf_from_qibullet NAO_URDF OUT", file=sys.stderr)
        return 2
    strip(Path(args[0]), Path(args[1]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
