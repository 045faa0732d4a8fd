"""The visual primitives of a URDF (boxes, cylinders, spheres) per link, for the live view."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from visual.errors import VisualError

__all__ = ["LinkVisual", "read_visuals"]

DEFAULT_RGBA = (0.6, 0.6, 0.65, 1.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkVisual:
    """One ``<visual>``: its shape in the link frame (metres, rotation as a quaternion)."""

    link: str
    kind: str
    """``box``, ``cylinder`` (along its local z) or ``sphere``."""
    size_m: tuple[float, ...]
    """box: x, y, z; cylinder: radius, length; sphere: radius."""
    position_m: tuple[float, float, float]
    wxyz: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]


def _floats(text: str | None, count: int, default: float = 0.0) -> tuple[float, ...]:
    values = tuple(float(v) for v in (text or "").split()) or (default,) * count
    if len(values) != count:
        raise ValueError(f"expected {count} numbers, got {text!r}")
    return values


def _rpy_to_wxyz(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def _rgba(
    material: ET.Element | None, named: dict[str, tuple[float, ...]]
) -> tuple[float, float, float, float]:
    values: tuple[float, ...] = DEFAULT_RGBA
    if material is not None:
        inline = material.find("color")
        if inline is not None:
            values = _floats(inline.get("rgba"), 4, 1.0)
        else:
            values = named.get(str(material.get("name")), DEFAULT_RGBA)
    r, g, b, a = values
    return (r, g, b, a)


def read_visuals(urdf: Path) -> list[LinkVisual]:
    """Every box, cylinder and sphere visual of `urdf` (meshes are skipped)."""
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise VisualError(f"cannot read the URDF {urdf}: {exc}") from exc
    materials: dict[str, tuple[float, ...]] = {}
    for material in root.iter("material"):
        color = material.find("color")
        if material.get("name") and color is not None:
            materials[str(material.get("name"))] = _floats(color.get("rgba"), 4, 1.0)
    visuals = []
    try:
        for link in root.iter("link"):
            for visual in link.iter("visual"):
                geometry = visual.find("geometry")
                if geometry is None or not len(geometry):
                    continue
                shape = geometry[0]
                if shape.tag == "box":
                    size = _floats(shape.get("size"), 3)
                elif shape.tag == "cylinder":
                    size = (float(shape.get("radius", 0)), float(shape.get("length", 0)))
                elif shape.tag == "sphere":
                    size = (float(shape.get("radius", 0)),)
                else:
                    continue
                origin = visual.find("origin")
                xyz = _floats(origin.get("xyz") if origin is not None else None, 3)
                rpy = _floats(origin.get("rpy") if origin is not None else None, 3)
                rgba = _rgba(visual.find("material"), materials)
                visuals.append(
                    LinkVisual(
                        link=str(link.get("name")),
                        kind=shape.tag,
                        size_m=size,
                        position_m=(xyz[0], xyz[1], xyz[2]),
                        wxyz=_rpy_to_wxyz(*rpy),
                        rgba=rgba,
                    )
                )
    except ValueError as exc:
        raise VisualError(f"{urdf}: a visual cannot be read: {exc}") from exc
    return visuals
