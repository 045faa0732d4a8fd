"""The continuous wrist (SPEC section 4): joints 4 and 5 point the flange's z along the operator's
hand, given the robot's own forearm, continuous along time and inside the joints' limits.

Geometry (robot-aligned frame, SPEC section 4). `ĥ = h/|h|`, `h = fingertip - wrist`, the
operator's hand. `R_0c` is the rotation of the robot's forearm frame at the same packet's
`(q1, q2, q3)`, by the robot's kinematics (`comau_description.kinematics.fk.forearm_rotation`,
the OPW form of ROBOT.md): its z is the forearm axis. `d = R_0cᵀ ĥ` is the hand in it, and the
flange's z in it is `(cos θ4 sin θ5, sin θ4 sin θ5, cos θ5)` with the OPW angles `θ = sign * q`.
In the robot's own joint values that is `w(q4, q5) = (sin q5 cos q4, sin q5 sin q4, cos q5)` of
`u = (s5 d_x, s4 s5 d_y, d_z)` (`s4`, `s5` the sign corrections: `(-1, +1)` on the Smart5 SiX,
joint 4 about -X), so `q5 = ±acos u_z` (the bend) and `q4` the hand's azimuth about the forearm
(`hand_in_forearm`).

Every direction of the hand has two wrists, `(q4, q5)` and `(q4 ± π, −q5)` (the branches), each
up to a multiple of 2π; joint 4's range (±210° on the Smart5 SiX) holds one turn and a sixth.
`ContinuousWrist.step` chooses, frame by frame:

- **Outside the singular band** (`ψ' ≥ band`, `ψ' = acos u_z` the hand's angle from the forearm
  axis): the wrist that points the hand exactly the
  operator's way, inside joint 4's limits, nearest the previous one (Euclidean distance in
  `(q4, q5)`): the wrist is continuous whenever the hand is. Joint 5 is clamped to its limits (a
  hand bent further than joint 5 reaches is followed as far as it goes).
- **Inside the band** (`ψ' < band`, a nearly straight wrist, where the azimuth is undefined and
  swings with the tracker's noise): joint 4 holds its value; joint 5 is the signed bend of the
  hand in joint 4's plane, `q5 = atan2(u·(cos q4, sin q4, 0), u_z)`, so that a hand passing
  straight through the singularity comes out on the other branch with joint 4 where it was.
- **Branch changes.** A hand that keeps circling its forearm (or a forearm that turns under a
  still hand, as joint 1 follows the reach around the body) winds joint 4 past
  its limit, so now and then joint 4 must change branch. Where it costs least is inside the band:
  a hand that passes through the straight wrist comes out on the other branch with joint 4 where
  it was, at no cost at all (the hold above does it). When the nearest exact wrist would take
  joint 4 past its limit elsewhere, the wrist changes branch at once, `(q4 ∓ π, −q5)`: a flip of
  180° through the straight wrist, half the travel of a 2π turn of joint 4 at the same bend and
  half its largest error on the way; it is counted in `forced`. Changing branch earlier near the
  band in anticipation (re-centring joint 4 when it is far from the middle, or giving it the most
  stroke in the direction the hand turns) was measured and made more branch changes, not fewer,
  on the synthetic operator and the bundled motion capture: `docs/wrist.md` (measured with the
  earlier, operator's-forearm frame; the rule itself does not depend on the frame).

Every step of joint 4 is at most π (each branch's candidate is the multiple of 2π nearest the
previous joint 4), so the server's unwrapping (`teleop_server.filters.continuous`, numpy.unwrap)
leaves the values as they are, and the filter then smooths them like every joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from comau_description.errors import DescriptionError
from comau_description.kinematics.fk import forearm_rotation
from comau_description.kinematics.geometry import OpwGeometry, opw_constants
from comau_description.profile import load_profile
from skeleton.vectors import DEGENERATE_NORM_M
from teleop_cli.flags import Flag
from teleop_server.comau.singular_bands import DEFAULT_WRIST_BAND_DEG, MAX_WRIST_BAND_DEG
from teleop_server.errors import RetargetError

Vec3 = tuple[float, float, float]

PI = math.pi
TWO_PI = 2.0 * math.pi

DEFAULT_SINGULAR_BAND_DEG = DEFAULT_WRIST_BAND_DEG
MAX_SINGULAR_BAND_DEG = MAX_WRIST_BAND_DEG

WristName = Literal["continuous", "thesis"]


class WristSettings(BaseModel):
    """The wrist of joints mode (`teleop-server --wrist`, `--wrist-singular-deg`; the `[wrist]`
    table of a configuration file, or `wrist = "thesis"` for its kind alone)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Annotated[WristName, Flag(name="--wrist")] = Field(
        default="continuous",
        description="joints 4-5: the flange along the hand, in the robot's forearm frame, "
        "continuous and within the limits (continuous), or eqs. 4.9-4.12 (thesis)",
    )
    singular_deg: Annotated[float, Flag(name="--wrist-singular-deg", metavar="DEG")] = Field(
        default=DEFAULT_SINGULAR_BAND_DEG,
        ge=0.0,
        le=MAX_SINGULAR_BAND_DEG,
        description="continuous wrist: within DEG of a straight wrist joint 4 holds",
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class WristLimits:
    """Joints 4 and 5's position limits, radians (the robot profile's)."""

    q4_min_rad: float
    q4_max_rad: float
    q5_min_rad: float
    q5_max_rad: float

    def __post_init__(self) -> None:
        values = (self.q4_min_rad, self.q4_max_rad, self.q5_min_rad, self.q5_max_rad)
        if not all(math.isfinite(v) for v in values):
            raise RetargetError(f"wrist limits must be finite, got {values}")
        if self.q4_max_rad - self.q4_min_rad < PI:
            raise RetargetError(
                "joint 4 needs a stroke of at least 180° to point the wrist every way, got "
                f"{math.degrees(self.q4_max_rad - self.q4_min_rad):g}°"
            )
        if not self.q5_min_rad < 0.0 < self.q5_max_rad:
            raise RetargetError("joint 5's range must hold the straight wrist (0)")


def comau_wrist_limits() -> WristLimits:
    """Joints 4 and 5's limits from the Comau's description (`comau_description.profile`)."""
    try:
        profile = load_profile()
    except DescriptionError as exc:
        raise RetargetError(f"cannot read the wrist limits of the Comau profile: {exc}") from exc
    low, high = profile.position_min_rad.tolist(), profile.position_max_rad.tolist()
    return WristLimits(q4_min_rad=low[3], q4_max_rad=high[3], q5_min_rad=low[4], q5_max_rad=high[4])


class ForearmFrame:
    """The robot's forearm frame by its kinematics (`comau_description`), and the operator's
    hand in it: what the continuous wrist points the flange along."""

    __slots__ = ("_k", "_s4", "_s5")

    def __init__(self, geometry: OpwGeometry) -> None:
        k = opw_constants(geometry)
        if k.offsets[3] != 0.0 or k.offsets[4] != 0.0:
            raise RetargetError("the continuous wrist needs joints 4 and 5 without OPW offsets")
        self._k = k
        self._s4, self._s5 = k.signs[3], k.signs[4]

    @classmethod
    def comau(cls) -> ForearmFrame:
        """The bundled Smart5 SiX's forearm."""
        try:
            return cls(load_profile().geometry)
        except DescriptionError as exc:
            raise RetargetError(f"cannot read the Comau's kinematics: {exc}") from exc

    def hand_in_forearm(self, q1: float, q2: float, q3: float, hand: Vec3) -> Vec3 | None:
        """`u` of the module docstring: the unit hand in the robot's forearm frame at
        `(q1, q2, q3)`, in the robot's signs of joints 4 and 5; None (hold) when `h` is shorter
        than `DEGENERATE_NORM_M`."""
        hx, hy, hz = hand
        h_len = math.sqrt(hx * hx + hy * hy + hz * hz)
        if h_len < DEGENERATE_NORM_M:
            return None
        r = forearm_rotation(q1, q2, q3, self._k)
        hx, hy, hz = hx / h_len, hy / h_len, hz / h_len
        d_x = r[0] * hx + r[3] * hy + r[6] * hz
        d_y = r[1] * hx + r[4] * hy + r[7] * hz
        d_z = r[2] * hx + r[5] * hy + r[8] * hz
        s5 = self._s5
        return (s5 * d_x, self._s4 * s5 * d_y, d_z)


TIE_RAD = math.radians(30.0)
"""Two branches whose joint travel from the previous wrist differs by less than this are a tie,
decided by the middle of joint 4's stroke: leaving the band after the hand turned about 90° about
its forearm, nearest-first would keep the branch that winds joint 4 towards its limit half the
time."""


class ContinuousWrist:
    """Joints 4 and 5 from the hand in the forearm frame, one frame at a time (module docstring).

    `step(u)` returns (q4, q5) in radians; the first frame after construction or `reset()`
    starts from the straight wrist (0, 0). Plain floats, no allocation beyond the result.
    """

    __slots__ = ("_band", "_limits", "_q4", "_q5", "forced")

    def __init__(self, *, singular_band_rad: float, limits: WristLimits) -> None:
        if not (math.isfinite(singular_band_rad) and 0.0 <= singular_band_rad < 0.5 * PI):
            raise RetargetError(
                f"the singular band must be in [0°, 90°), got {math.degrees(singular_band_rad)}°"
            )
        self._band = singular_band_rad
        self._limits = limits
        self._q4 = 0.0
        self._q5 = 0.0
        self.forced = 0
        """Branch changes forced by joint 4's limit (the nearest exact wrist was past it)."""

    @property
    def singular_band_rad(self) -> float:
        return self._band

    @property
    def limits(self) -> WristLimits:
        return self._limits

    @property
    def value(self) -> tuple[float, float]:
        """The last (q4, q5) returned, (0, 0) before any."""
        return self._q4, self._q5

    def reset(self) -> None:
        """A new run: the straight wrist again (the counter is kept)."""
        self._q4 = 0.0
        self._q5 = 0.0

    def step(self, u: Vec3) -> tuple[float, float]:
        """The wrist (q4, q5) for the hand direction `u` in the forearm frame (unit)."""
        ux, uy, uz = u
        bend = math.atan2(math.hypot(ux, uy), uz)
        limits = self._limits
        if bend < self._band:
            q4 = self._q4
            q5 = math.atan2(ux * math.cos(q4) + uy * math.sin(q4), uz)
        else:
            q4, q5 = self._nearest_exact(math.atan2(uy, ux), bend)
        q5 = min(max(q5, limits.q5_min_rad), limits.q5_max_rad)
        self._q4, self._q5 = q4, q5
        return q4, q5

    def _nearest_exact(self, azimuth: float, bend: float) -> tuple[float, float]:
        """The exact wrist inside joint 4's limits nearest the previous one, joint 4 within pi
        of where it was (so that numpy.unwrap leaves it); a branch change when the nearest of
        the two (limits ignored) is past them, counted in `forced`. Two wrists that cost about
        the same to reach (within `TIE_RAD`: a hand that turned about 90° about its forearm
        while nearly straight) go to the one nearer the middle of joint 4's stroke.

        Each branch's candidate is its multiple of 2 pi nearest the previous joint 4. Joint 4's
        stroke being at least pi, one of the two is inside the limits."""
        low, high = self._limits.q4_min_rad, self._limits.q4_max_rad
        middle = 0.5 * (low + high)
        q4_prev, q5_prev = self._q4, self._q5
        best_q4 = best_q5 = other_q4 = 0.0
        best = other = free = math.inf
        for base, q5 in ((azimuth, bend), (azimuth + PI, -bend)):
            q4 = base + TWO_PI * round((q4_prev - base) / TWO_PI)
            d = math.hypot(q4 - q4_prev, q5 - q5_prev)
            free = min(free, d)
            if not low <= q4 <= high:
                continue
            if d < best:
                other, other_q4 = best, best_q4
                best, best_q4, best_q5 = d, q4, q5
            else:
                other, other_q4 = d, q4
        if best > free:
            self.forced += 1
        elif other - best < TIE_RAD and abs(other_q4 - middle) < abs(best_q4 - middle):
            return other_q4, -best_q5
        return best_q4, best_q5
