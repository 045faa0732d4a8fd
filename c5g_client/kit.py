"""The Comau kit: a C5G Open arm (the bundled Smart5 SiX, or another Comau profile) plugged into the
LPC runtime (`lpc.kit.RobotKit`).

What it supplies to the composition root (`lpc.assemble`):

- the description: the profile's name, URDF, six joints, their position, velocity, acceleration
  and jerk limits and home (the calibration pose);
- the link policy: the Comau's modes (``j`` and ``i``), a backlog drained newest-wins;
- the robot stand-in: `RobotSim`, the profile's URDF in pybullet, one step a period;
- the target stage: `JointTargetStage` (IK of an ``i`` pose, the C5G modality, the limits clamp);
- the interpolator: ``--interpolator`` (Ruckig by default) with the velocity feed-forward of
  ``--feedforward``;
- the dry tick's shadow parts: the same stage and interpolator (without feed-forward), unused by
  the run;
- the report's ``interpolator``: the interpolator's name, and the feed-forward when in effect;
  its ``packets.ik_brought_back`` and ``ik_brought_back`` section: the ``i`` poses brought back
  into the workspace, counted by distance (`JointTargetStage.report_section`).

The kit holds no period: the root gives it the loop's `Period` when it builds a part.
"""

from __future__ import annotations

from collections.abc import Iterable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from c5g_client.config import ClientConfig, ModalityName
from c5g_client.feedforward import (
    DEFAULT_LEAD,
    DEFAULT_OVERSHOOT_DEG,
    DEFAULT_WINDOW,
    FeedForwardName,
    feedforward_in_effect,
    with_feedforward,
)
from c5g_client.interpolators import InterpolatorName, make_interpolator
from c5g_client.modality import Modality
from c5g_client.profile import RobotProfile, load_profile
from c5g_client.sim import RobotSim
from c5g_client.target import JointTargetStage
from lpc.components import Interpolator, LinkLike, SimLike, TargetStage
from lpc.kit import LinkPolicy, Period, RobotDescription, RunExtras, ShadowParts
from protocol import COMAU_MODES

__all__ = ["KIT", "MODALITY_BY_NAME", "ComauKit", "describe", "describe_file"]

KIT = "comau"
"""The kit's name: `c5g-client`'s robot, the tools' ``--robot comau``."""

MODALITY_BY_NAME = {
    ModalityName.ABSOLUTE: Modality.CRCOPEN_POS_ABSOLUTE,
    ModalityName.RELATIVE: Modality.CRCOPEN_POS_RELATIVE,
    ModalityName.ADDITIVE: Modality.CRCOPEN_POS_ADDITIVE,
}
"""The C5G modality that `--modality` enters from LISTEN at start."""
LINK_POLICY = LinkPolicy(modes=COMAU_MODES)


def describe(profile: RobotProfile | None = None) -> RobotDescription:
    """What a tool needs to know of a Comau arm (`lpc.kit.RobotDescription`; default: the bundled
    Smart5 SiX): bolted to the world, every joint of its URDF driven."""
    profile = profile if profile is not None else load_profile()
    return RobotDescription(
        kit=KIT,
        name=profile.name,
        urdf_path=profile.urdf_path,
        joint_names=tuple(profile.joint_names),
        position_min_rad=_floats(profile.position_min_rad),
        position_max_rad=_floats(profile.position_max_rad),
        max_velocity_rad_s=_floats(profile.max_velocity_rad_s),
        max_acceleration_rad_s2=_floats(profile.max_acceleration_rad_s2),
        max_jerk_rad_s3=_floats(profile.max_jerk_rad_s3),
        home_rad=_floats(profile.home_rad),
    )


def describe_file(path: Path | None = None) -> RobotDescription:
    """`describe` of the profile file at `path` (None: the bundled one); `ProfileError` naming
    the file and the field when it does not load."""
    return describe(load_profile(path))


def _floats(values: Iterable[float]) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


@dataclass(frozen=True, slots=True, kw_only=True)
class ComauKit:
    """A Comau arm for the runtime (`lpc.kit.RobotKit`; the module docstring says what it
    supplies)."""

    profile: RobotProfile
    modality: Modality = Modality.CRCOPEN_POS_ABSOLUTE
    """The modality entered from LISTEN at start (`CRCOPEN_LISTEN`: it stays there)."""
    interpolator: InterpolatorName = InterpolatorName.RUCKIG
    feedforward: FeedForwardName = "auto"
    feedforward_window: int = DEFAULT_WINDOW
    feedforward_lead: float = DEFAULT_LEAD
    feedforward_overshoot_deg: float = DEFAULT_OVERSHOOT_DEG

    @classmethod
    def from_config(cls, config: ClientConfig, *, profile: RobotProfile | None = None) -> ComauKit:
        """The kit of a `c5g-client` configuration (its profile loaded, unless given)."""
        return cls(
            profile=profile if profile is not None else load_profile(config.profile_path),
            modality=MODALITY_BY_NAME[config.modality],
            interpolator=config.interpolator,
            feedforward=config.feedforward,
            feedforward_window=config.feedforward_window,
            feedforward_lead=config.feedforward_lead,
            feedforward_overshoot_deg=config.feedforward_overshoot_deg,
        )

    @property
    def description(self) -> RobotDescription:
        return describe(self.profile)

    @property
    def link_policy(self) -> LinkPolicy:
        return LINK_POLICY

    def open_sim(
        self, period: Period, *, link: LinkLike, gui: bool
    ) -> AbstractContextManager[SimLike]:
        return RobotSim(self.profile, period.s, gui=gui)

    def make_stage(self, sim: SimLike) -> TargetStage:
        return JointTargetStage(self.profile, self.modality)

    def make_interpolator(self, period: Period) -> Interpolator:
        return with_feedforward(
            self.feedforward,
            make_interpolator(self.interpolator.value, self.profile, period.s),
            self.profile,
            period.s,
            window=self.feedforward_window,
            lead=self.feedforward_lead,
            overshoot_deg=self.feedforward_overshoot_deg,
        )

    def make_shadow(self, period: Period) -> ShadowParts:
        # The interpolator the loop runs, feed-forward included: its estimate and Ruckig's
        # calculation of a target with a velocity are a packet tick's largest work (docs/tick.md).
        return ShadowParts(
            stage=JointTargetStage(self.profile, self.modality),
            interpolator=self.make_interpolator(period),
        )

    def run_extras(self, sim: SimLike, stage: TargetStage) -> RunExtras:
        name = self.interpolator.value
        in_effect = feedforward_in_effect(self.feedforward, name)
        interpolator = name + (" (feed-forward velocity)" if in_effect == "velocity" else "")
        if not isinstance(stage, JointTargetStage):
            return RunExtras(interpolator=interpolator)
        return RunExtras(
            interpolator=interpolator,
            packets={"ik_brought_back": stage.brought_back},
            sections={"ik_brought_back": stage.report_section()},
        )
