"""The workspace edge (SPEC section 6, step 2): an ``i`` pose the arm cannot reach becomes the
nearest reachable one, so that the robot slides along the edge of its workspace with the operator
and never freezes on an unreachable stream.

`nearest_reachable_values` solves an ``i`` packet's pose for the loop, in three steps:

1. **The reach.** The wrist centre (the flange position less the flange's offset along its
   normal) must lie within the arm's reach of the shoulder (axis 2, in the plane of joint 1
   facing the wrist centre): between `|c2 - κ| + EDGE_MARGIN_M` and `c2 + κ - EDGE_MARGIN_M`
   (upper arm `c2`, forearm `κ`). A wrist centre outside is brought back along the line to the
   shoulder to that distance, the orientation kept: the flange moves by the same vector.
2. **The solution** nearest the current joints, exact and inside the joint limits, followed
   continuously near the wrist and shoulder singularities (`singular`: joint 4 held where joint
   5 is near 0, keeping the sum of joints 4 and 6; joint 1 held near axis 1).
3. **The limits.** When no exact solution is inside the joint limits (joint 1 behind the base,
   joint 3 folded further than it goes, joint 5 bent beyond 130°), the joints that have no
   equivalent inside their limits are clamped, the arm's first, and the wrist is solved for the
   arm that is there: the orientation kept as far as the wrist reaches it.

It returns how far the flange was brought back (metres, the distance between the pose asked and
the pose reached; 0.0 for a pose reached as it is), or NaN for a pose with no solution at all (a
non-finite value). Scalar ``math``, the only objects made are a few tuples and floats.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy.typing as npt

from comau_description.kinematics.fk import flange_position_m
from comau_description.kinematics.geometry import OpwConstants, opw_constants
from comau_description.kinematics.ik import LimitedArm, solve_nearest
from comau_description.kinematics.rotations import FloatArray, floats, zyz

EDGE_MARGIN_M = 1e-3
"""The edge is a millimetre inside the full stretch (and the full fold): there the elbow is still
bent about 4.6°, its two solutions are apart, and joints 2 and 3 turn at a finite speed for a
target that slides along the edge (at the full stretch they would not)."""


def reach_m(k: OpwConstants) -> tuple[float, float]:
    """The distances of the wrist centre from the shoulder the arm reaches, within the margin."""
    return abs(k.c2 - k.kappa) + EDGE_MARGIN_M, k.c2 + k.kappa - EDGE_MARGIN_M


def wrist_centre_inside(
    k: OpwConstants, cx: float, cy: float, cz: float, t1_hint: float
) -> tuple[float, float, float]:
    """The wrist centre brought back inside the reach along the line to the shoulder (itself
    when it is inside). The shoulder is axis 2 in the plane of joint 1 facing the wrist centre
    (joint 1 as it is when the wrist centre is on axis 1)."""
    radius_sq = cx * cx + cy * cy
    lateral = k.b
    along = math.sqrt(max(radius_sq - lateral * lateral, 0.0))  # from axis 1, in the plane
    x, z = along - k.a1, cz - k.c1  # from the shoulder, in the plane
    distance = math.sqrt(x * x + z * z)
    inner, outer = reach_m(k)
    if inner <= distance <= outer:
        return cx, cy, cz
    plane = math.atan2(cy, cx) - math.atan2(lateral, along) if radius_sq > 0.0 else t1_hint
    if distance == 0.0:
        x, z, distance = 1.0, 0.0, 1.0  # on the shoulder itself: out along the plane
    scale = min(max(distance, inner), outer) / distance
    along = x * scale + k.a1
    cos_p, sin_p = math.cos(plane), math.sin(plane)
    return (
        along * cos_p - lateral * sin_p,
        along * sin_p + lateral * cos_p,
        z * scale + k.c1,
    )


def nearest_reachable(
    position_m: Sequence[float],
    rotation: Sequence[float],
    cur: Sequence[float],
    profile: LimitedArm,
    out: FloatArray,
) -> float:
    """The three steps of the module docstring for a pose (metres, row-major rotation); the
    solution in ``out``; returns how far the flange was brought back (m), NaN for none."""
    p, r = position_m, rotation
    if not math.isfinite(sum(p) + sum(r) + sum(cur)):
        return math.nan
    k = opw_constants(profile.geometry)
    cx, cy, cz = p[0] - k.c4 * r[2], p[1] - k.c4 * r[5], p[2] - k.c4 * r[8]
    t1_hint = k.signs[0] * cur[0] + k.offsets[0]
    ix, iy, iz = wrist_centre_inside(k, cx, cy, cz, t1_hint)
    moved = (ix - cx, iy - cy, iz - cz)
    inside = (p[0] + moved[0], p[1] + moved[1], p[2] + moved[2])
    best = solve_nearest(inside, r, cur, profile, follow=True)
    if best is not None:
        brought_back = math.sqrt(moved[0] ** 2 + moved[1] ** 2 + moved[2] ** 2)
    else:
        best = solve_nearest(inside, r, cur, profile, follow=True, clamp=True)
        if best is None:
            return math.nan
        x, y, z = flange_position_m(best, k)
        brought_back = math.sqrt((x - p[0]) ** 2 + (y - p[1]) ** 2 + (z - p[2]) ** 2)
    out[0], out[1], out[2], out[3], out[4], out[5] = best
    return brought_back


def nearest_reachable_values(
    values: npt.ArrayLike, q_current_rad: npt.ArrayLike, profile: LimitedArm, out: FloatArray
) -> float:
    """`nearest_reachable` of an ``i`` packet's values (x, y, z mm; ZYZ degrees): the form for
    the control loop. Returns how far the flange was brought back, in metres."""
    x_mm, y_mm, z_mm, phi, theta, psi = floats(values, 6)
    rotation = zyz(math.radians(phi), math.radians(theta), math.radians(psi))
    position = (x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3)
    return nearest_reachable(position, rotation, floats(q_current_rad, 6), profile, out)
