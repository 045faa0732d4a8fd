"""Joint-name mappings from BVH skeletons to our anatomical names (SPEC section 3).

Each mapping gives, for each of our names, alternatives tried in order; an alternative is a tuple of
BVH points whose mean is taken (so `("Head", "Head/End")` is the middle of the head segment).
`JOINT/End` is the End Site of JOINT. Names are compared after dropping a namespace prefix
(`mixamorig:Hips` -> `Hips`).

Hand points, the same rule for every layout (thesis 4.2.1: `left_hand` is the hand's centroid,
`left_wrist`/`left_fingertip` lie half a hand length before and after it along the hand):

- `*_wrist` is the BVH wrist joint (`LeftWrist`, `LeftHand`): the origin of the hand segment;
- `*_fingertip` is the far end of the hand: the tip of the middle (or index) finger where the
  skeleton has fingers, else the hand's End Site;
- `*_hand` is the midpoint of the two (the centroid of a straight hand). It is derived by the BVH
  source, not listed here.

`torso` is the midpoint of the root (hips) and the neck for every layout: NiTE's torso point sits
at mid-trunk, and spine joints are spread differently by every exporter.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from teleop_server.errors import SourceError

Alternatives = tuple[tuple[str, ...], ...]

_NAMESPACE = re.compile(r"^[^:]*:")
DERIVED_HAND_NAMES = ("left_hand", "right_hand")
"""Computed as the midpoint of `*_wrist` and `*_fingertip`."""


def strip_namespace(name: str) -> str:
    """`mixamorig:LeftArm` -> `LeftArm`; `LeftWrist/End` keeps its suffix."""
    return _NAMESPACE.sub("", name)


@dataclass(frozen=True, slots=True, kw_only=True)
class BvhMapping:
    """A named layout: our joint name -> alternatives of BVH points (after `strip_namespace`)."""

    name: str
    description: str
    points: Mapping[str, Alternatives]
    namespace: str | None = None
    """A name prefix (regex) typical of the layout: files carrying it try this layout first."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", MappingProxyType(dict(self.points)))

    def matches_namespace(self, raw_names: Iterable[str]) -> bool:
        if self.namespace is None:
            return True
        return any(re.match(self.namespace, name) for name in raw_names)

    def resolve(self, names: Iterable[str]) -> tuple[dict[str, tuple[str, ...]], list[str]]:
        """(our name -> the BVH points to average, our names that no alternative resolves)."""
        available = set(names)
        resolved: dict[str, tuple[str, ...]] = {}
        missing: list[str] = []
        for ours, alternatives in self.points.items():
            for alternative in alternatives:
                if all(part in available for part in alternative):
                    resolved[ours] = alternative
                    break
            else:
                missing.append(ours)
        return resolved, missing


def _sided(template: Mapping[str, Alternatives]) -> dict[str, Alternatives]:
    """Expand `side_x` entries written with `{S}` (Left/Right) into left_x and right_x."""
    points: dict[str, Alternatives] = {}
    for ours, alternatives in template.items():
        if ours.startswith("side_"):
            for side, bvh_side in (("left", "Left"), ("right", "Right")):
                points[side + ours[4:]] = tuple(
                    tuple(part.format(S=bvh_side) for part in alt) for alt in alternatives
                )
        else:
            points[ours] = alternatives
    return points


MOCAPBANK = BvhMapping(
    name="mocapbank",
    description="MocapBank: Hips, Chest, Chest2, LeftCollar, LeftShoulder, LeftElbow, LeftWrist",
    points=_sided(
        {
            "head": (("Head", "Head/End"), ("Head",)),
            "neck": (("Neck",),),
            "torso": (("Hips", "Neck"),),
            "side_shoulder": (("{S}Shoulder",),),
            "side_elbow": (("{S}Elbow",),),
            "side_wrist": (("{S}Wrist",),),
            "side_fingertip": (("{S}Wrist/End",),),
            "side_hip": (("{S}Hip",),),
            "side_knee": (("{S}Knee",),),
            "side_foot": (("{S}Ankle",),),
        }
    ),
)

CMU = BvhMapping(
    name="cmu",
    description="CMU (cgspeed): Hips, Spine, Spine1, Neck, Head, LeftArm, LeftForeArm, LeftHand",
    points=_sided(
        {
            "head": (("Head", "Head/End"), ("Head",)),
            "neck": (("Neck",), ("Neck1",)),
            "torso": (("Hips", "Neck"), ("Hips", "Neck1")),
            "side_shoulder": (("{S}Arm",),),
            "side_elbow": (("{S}ForeArm",),),
            "side_wrist": (("{S}Hand",),),
            "side_fingertip": (
                ("{S}HandIndex1/End",),
                ("{S}HandIndex1",),
                ("{S}FingerBase/End",),
                ("{S}FingerBase",),
                ("{S}Hand/End",),
            ),
            "side_hip": (("{S}UpLeg",),),
            "side_knee": (("{S}Leg",),),
            "side_foot": (("{S}Foot",),),
        }
    ),
)

MIXAMO = BvhMapping(
    name="mixamo",
    description="Mixamo: mixamorig:Hips, Spine, Spine1, Spine2, Neck, Head, LeftArm, LeftForeArm",
    namespace=r"mixamorig\d*:",
    points=_sided(
        {
            "head": (("Head", "HeadTop_End"), ("Head", "Head/End"), ("Head",)),
            "neck": (("Neck",),),
            "torso": (("Hips", "Neck"),),
            "side_shoulder": (("{S}Arm",),),
            "side_elbow": (("{S}ForeArm",),),
            "side_wrist": (("{S}Hand",),),
            "side_fingertip": (
                ("{S}HandMiddle4",),
                ("{S}HandMiddle3/End",),
                ("{S}HandMiddle3",),
                ("{S}HandIndex4",),
                ("{S}HandIndex3/End",),
                ("{S}HandIndex3",),
                ("{S}Hand/End",),
            ),
            "side_hip": (("{S}UpLeg",),),
            "side_knee": (("{S}Leg",),),
            "side_foot": (("{S}Foot",),),
        }
    ),
)

MAPPINGS: Mapping[str, BvhMapping] = MappingProxyType(
    {mapping.name: mapping for mapping in (MIXAMO, MOCAPBANK, CMU)}
)
"""Auto-detection: a layout whose namespace the file carries, then the others in this order."""


def choose_mapping(
    raw_names: Iterable[str], *, forced: str | None, where: str
) -> tuple[BvhMapping, dict[str, tuple[str, ...]]]:
    """The mapping to use and its resolution to raw BVH point names.

    `forced` names a mapping (error if it does not fit); None auto-detects.
    """
    raw = list(raw_names)
    by_stripped: dict[str, str] = {}
    for name in raw:
        by_stripped.setdefault(strip_namespace(name), name)
    if forced is not None and forced not in MAPPINGS:
        raise SourceError(f"{where}: unknown BVH mapping {forced!r} (known: {', '.join(MAPPINGS)})")
    if forced is not None:
        candidates = [MAPPINGS[forced]]
    else:  # a layout whose namespace the file carries first; namespaced layouts also match bare
        namespaced = [m for m in MAPPINGS.values() if m.namespace is not None]
        candidates = [m for m in namespaced if m.matches_namespace(raw)]
        candidates += [m for m in MAPPINGS.values() if m.namespace is None]
        candidates += [m for m in namespaced if m not in candidates]
    reasons: list[str] = []
    for mapping in candidates:
        resolved, missing = mapping.resolve(by_stripped)
        if not missing:
            return mapping, {
                ours: tuple(by_stripped[part] for part in parts) for ours, parts in resolved.items()
            }
        reasons.append(f"{mapping.name} lacks {', '.join(missing)}")
    raise SourceError(f"{where}: no joint-name mapping fits this skeleton ({'; '.join(reasons)})")
