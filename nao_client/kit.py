"""The NAO kit: the NAO humanoid (its two arms and its walk) plugged into the LPC runtime
(`lpc.kit.RobotKit`).

What it supplies to the composition root (`lpc.assemble`):

- the description: the profile's name and URDF, the six arm joints of the ``a`` packet
  (`ARM_JOINTS`), their limits from the URDF, their constant speeds and the crouch posture's
  values as home; every other joint's crouch and stand values and posture speeds
  (`lpc.kit.Postures`), and the floating base on the left sole (`lpc.kit.FloatingBase`);
- the link policy: NAO's modes (``a``, ``w``; a Comau stream is a bad mode and drops the link)
  and one packet a tick, so that every packet is applied in turn: with the LPC's newest-wins
  rule an ``a`` of the next frame could supersede a ``w`` read in the same tick and lose a walk
  command;
- the robot stand-in: `NaoSim` (qibullet's NAO in pybullet, the base moved by the walk);
- the target stage: `NaoTargetStage` (``a``: the arms' target; ``w``: the walk command);
- the interpolator: `ConstantSpeedInterpolator`, the arms at a constant fraction of their speed;
- the dry tick's shadow parts: a second stage whose walk commands go nowhere, and a second
  interpolator;
- the report's extras: ``packets.walk_rejected``, the ``nao`` section (walk timeouts, posture,
  the base's final pose, the arms' speeds) and the CSV's walk and base columns
  (`nao_client.sim.WALK_COLUMNS`).

The kit holds no period: the root gives it the loop's `Period` when it builds a part.
"""

from __future__ import annotations

import math
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from lpc.components import Interpolator, LinkLike
from lpc.kit import (
    FloatingBase,
    LinkPolicy,
    Period,
    Postures,
    RobotDescription,
    RunExtras,
    ShadowParts,
)
from nao_client.config import DEFAULT_WALK_TIMEOUT_S, NaoClientConfig
from nao_client.motion import ConstantSpeedInterpolator
from nao_client.profile import ARM_JOINTS, POSTURES, NaoProfile, load_nao_profile
from nao_client.sim import NaoSim
from nao_client.target import NaoTargetStage
from protocol import NAO_MODES, PACKET_SIZE

__all__ = ["INTERPOLATOR", "KIT", "LINK_POLICY", "NaoKit", "describe", "describe_file"]

KIT = "nao"
"""The kit's name: `nao-client`'s robot, the tools' ``--robot nao``."""

INTERPOLATOR = "constant-speed"
"""The report's ``interpolator`` of a NAO run."""
LINK_POLICY = LinkPolicy(modes=NAO_MODES, max_bytes_per_tick=PACKET_SIZE)
HOME_POSTURE = POSTURES[0]
"""NAO starts crouched (paper V): its arms start at this posture's values (the first posture is
the one a robot starts in, `lpc.kit.Postures`)."""


def describe(profile: NaoProfile | None = None) -> RobotDescription:
    """What a tool needs to know of the NAO the loop drives (`lpc.kit.RobotDescription`; default:
    the bundled NAO): its six arm joints, moved at their constant speeds (so without an
    acceleration limit), every other joint in the crouch or the stand posture, and its floating
    base standing on the left sole."""
    profile = profile if profile is not None else load_nao_profile()
    lower, upper = profile.arm_limits_rad()
    home = profile.posture_rad(HOME_POSTURE)
    undriven = [j for j in profile.joints if j.name not in ARM_JOINTS]
    values = [profile.posture_rad(p) for p in POSTURES]
    return RobotDescription(
        kit=KIT,
        name=profile.name,
        urdf_path=profile.urdf,
        joint_names=ARM_JOINTS,
        position_min_rad=tuple(float(v) for v in lower),
        position_max_rad=tuple(float(v) for v in upper),
        max_velocity_rad_s=tuple(float(v) for v in profile.arm_speed_rad_s()),
        max_acceleration_rad_s2=(math.inf,) * len(ARM_JOINTS),
        max_jerk_rad_s3=(math.inf,) * len(ARM_JOINTS),
        home_rad=tuple(home[name] for name in ARM_JOINTS),
        postures=Postures(
            names=POSTURES,
            joints_rad=tuple({j.name: posture[j.name] for j in undriven} for posture in values),
            speed_rad_s={
                j.name: profile.posture_speed_fraction * j.velocity_rad_s for j in undriven
            },
        ),
        floating_base=FloatingBase(foot_link=profile.sole_link),
    )


def describe_file(path: Path | None = None) -> RobotDescription:
    """`describe` of the profile file at `path` (None: the bundled one); `NaoProfileError`
    naming the file and the field when it does not load."""
    return describe(load_nao_profile(path))


class _NoWalk:
    """The shadow stage's robot: a walk command it is given goes nowhere."""

    __slots__ = ()

    def set_walk(self, vx_m_s: float, vy_m_s: float, omega_rad_s: float, standing: bool) -> None:
        """Nothing: the dry tick must not move the robot."""


@dataclass(frozen=True, slots=True, kw_only=True)
class NaoKit:
    """The NAO for the runtime (`lpc.kit.RobotKit`; the module docstring says what it
    supplies)."""

    profile: NaoProfile
    walk_timeout_s: float = DEFAULT_WALK_TIMEOUT_S
    """No `w` packet for this long stops the walk."""

    @classmethod
    def from_config(cls, config: NaoClientConfig, *, profile: NaoProfile | None = None) -> NaoKit:
        """The kit of a `nao-client` configuration (its profile loaded, unless given)."""
        return cls(
            profile=profile if profile is not None else load_nao_profile(config.profile_path),
            walk_timeout_s=config.walk_timeout_s,
        )

    @property
    def description(self) -> RobotDescription:
        return describe(self.profile)

    @property
    def link_policy(self) -> LinkPolicy:
        return LINK_POLICY

    def open_sim(
        self, period: Period, *, link: LinkLike, gui: bool
    ) -> AbstractContextManager[NaoSim]:
        return NaoSim(
            self.profile, period.s, gui=gui, walk_timeout_s=self.walk_timeout_s, link=link
        )

    def make_stage(self, sim: NaoSim) -> NaoTargetStage:
        return NaoTargetStage(self.profile, sim)

    def make_interpolator(self, period: Period) -> Interpolator:
        lower, upper = self.profile.arm_limits_rad()
        return ConstantSpeedInterpolator(
            speed_rad_s=self.profile.arm_speed_rad_s(),
            lower_rad=lower,
            upper_rad=upper,
            period_s=period.s,
        )

    def make_shadow(self, period: Period) -> ShadowParts:
        return ShadowParts(
            stage=NaoTargetStage(self.profile, _NoWalk()),
            interpolator=self.make_interpolator(period),
        )

    def run_extras(self, sim: NaoSim, stage: NaoTargetStage) -> RunExtras:
        return RunExtras(
            interpolator=INTERPOLATOR,
            packets={"walk_rejected": stage.walk_rejected},
            sections={
                "nao": {
                    "walk_timeouts": sim.walk_timeouts,
                    "standing": sim.standing,
                    "base_final": {"x_m": sim.x_m, "y_m": sim.y_m, "yaw_rad": sim.yaw_rad},
                    "arm_speed_rad_s": [float(v) for v in self.profile.arm_speed_rad_s()],
                }
            },
            columns=sim.base_record().columns,
        )
