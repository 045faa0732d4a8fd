"""Continuity at the singularities of an OPW arm: the solution the loop follows near the wrist and
the shoulder singularities, where the exact one turns joints 4 and 6 (or joint 1) at any speed.

**Wrist** (joint 5 near 0, axes 4 and 6 aligned: only the sum of joints 4 and 6 is defined).
Near it the exact joint 4 is the azimuth of the flange's approach about the forearm, which a small
change of the pose swings by up to 180°, with joint 6 swinging back by as much: the wrist flip.
So joint 4 is *not* driven by that azimuth there. With `sin θ5` below `WRIST_HOLD_SIN`, joint 4
keeps the current joint 4 (the hint) and joints 5 and 6 are the best fit for it: the sum of 4 and
6 is kept, and joints 4 and 6 never spin against each other. From `WRIST_HOLD_SIN` to
`WRIST_FOLLOW_SIN` joint 4 moves from the hint towards the exact azimuth (a smoothstep of
`sin θ5`), and beyond it the solution is exact. For a fixed joint 4 the fit is exact in closed
form: with `M = Rz(-θ4) R_ce` (`R_ce` the wrist's rotation, `Rz(θ4) Ry(θ5) Rz(θ6)` when exact),
`θ5 = atan2(M13, M33)` (the approach projected on joint 4's plane) and
`θ6 = atan2(M21, M22)` (its second row, `(sin θ6, cos θ6, 0)` for every `θ5`). The orientation
error is the part of the approach across joint 4's plane, at most `asin(WRIST_FOLLOW_SIN)`, and 0
at the singularity itself.

**Shoulder** (the wrist centre on axis 1, joint 1 undefined; an arm with no lateral offset,
`b = 0`). Within `SHOULDER_HOLD_M` of axis 1 the arm's plane (joint 1) holds the current joint
1, from there to `SHOULDER_FOLLOW_M` it blends towards the exact bearing the same way, and the
wrist centre is reached in that plane: the position error is its distance across the plane (at
most `SHOULDER_HOLD_M` where joint 1 holds, 0 on the axis itself). A wrist centre that passes
the axis closely then asks the arm to lean over (joints 2 and 3) rather than to turn about it.

Both blends start from the current joints at every packet, so in the blending zone the solution
closes the gap to the exact one by the blend's weight at each packet (a first-order follower).

**Elbow** (the arm stretched): `comau_description.kinematics.reach` keeps the wrist centre a margin
inside the full stretch, where the two elbow solutions stay apart and joints 2 and 3 move at
finite speed for a target that slides along the edge.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

WRIST_HOLD_SIN = math.sin(math.radians(2.0))
"""Below 2° of joint 5, joint 4 holds: the azimuth of the approach is the tracker's noise there,
and a 1° pass at 20°/s would ask joint 4 for 1100°/s (2.5 times its top speed)."""
WRIST_FOLLOW_SIN = math.sin(math.radians(5.0))
"""Beyond 5° of joint 5 the wrist is exact; in between it blends (the largest orientation error)."""
SHOULDER_HOLD_M = 0.01
"""Within 10 mm of axis 1 joint 1 holds: the position error is at most that, on a pass that would
otherwise turn joint 1 by up to 180° (past its ±170° limits, from most poses)."""
SHOULDER_FOLLOW_M = 0.02
"""Beyond 20 mm of axis 1 joint 1 is exact; in between it blends."""


def smoothstep(x: float) -> float:
    """0 below 0, 1 above 1, `3x² - 2x³` between: continuous, with zero slope at both ends."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


def toward(hint: float, exact: float, weight: float) -> float:
    """`hint + weight * d`, `d` the difference from `hint` to `exact` modulo pi, in [-pi/2, pi/2]
    (an angle and the angle + pi give the same plane or the same axis)."""
    return hint + weight * math.remainder(exact - hint, math.pi)


def wrist_for_joint4(t4: float, rce: Sequence[float]) -> tuple[float, float, float]:
    """(θ4, θ5, θ6) with θ4 given: the best fit of `Rz(θ4) Ry(θ5) Rz(θ6)` to the wrist rotation
    `rce` (row-major 3x3), exact when θ4 is the exact azimuth or θ5 = 0."""
    e11, e12, e13, e21, e22, e23, _, _, e33 = rce
    c4, s4 = math.cos(t4), math.sin(t4)
    t5 = math.atan2(c4 * e13 + s4 * e23, e33)
    t6 = math.atan2(c4 * e21 - s4 * e11, c4 * e22 - s4 * e12)
    return t4, t5, t6


def wrist_near_singularity(
    sin5: float, rce: Sequence[float], t4_hint: float
) -> tuple[float, float, float]:
    """The followed wrist (θ4, θ5, θ6) for `sin θ5` below `WRIST_FOLLOW_SIN` (beyond it, this is
    the exact solution nearest the hint's branch)."""
    weight = smoothstep((sin5 - WRIST_HOLD_SIN) / (WRIST_FOLLOW_SIN - WRIST_HOLD_SIN))
    t4 = t4_hint if weight == 0.0 else toward(t4_hint, math.atan2(rce[5], rce[2]), weight)
    return wrist_for_joint4(t4, rce)


def shoulder_plane(cx: float, cy: float, t1_hint: float) -> float | None:
    """The arm's plane (θ1 of the forward solutions) for a wrist centre within `SHOULDER_FOLLOW_M`
    of axis 1, else None (the exact bearing applies)."""
    radius = math.hypot(cx, cy)
    if radius >= SHOULDER_FOLLOW_M:
        return None
    weight = smoothstep((radius - SHOULDER_HOLD_M) / (SHOULDER_FOLLOW_M - SHOULDER_HOLD_M))
    return t1_hint if weight == 0.0 else toward(t1_hint, math.atan2(cy, cx), weight)
