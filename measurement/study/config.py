"""The interpolator study's configuration (pydantic): what the `c5g-compare-interpolators` flags
and its `--config` TOML file set, validated once (the flags are generated from the fields:
`teleop_cli`).

Field names are the flags with dashes turned into underscores, but for ``--duration``
(``duration_s``), ``--json`` (``json_path``) and ``--plot`` (``plot_path``). The filters'
parameters are the server's own models and flags (`FilterSettings`' window, `OneEuroParameters`,
`WristOneEuroParameters`): ``--filter-window``, ``--one-euro-*`` and ``--one-euro-wrist-*``, the
tables ``[one_euro]`` and ``[one_euro_wrist]`` of the file; `StudyConfig.filter_settings` is the
server's `FilterSettings` of one filter kind with them.
"""

from __future__ import annotations

import typing
from pathlib import Path
from typing import Annotated, Literal

import annotated_types
from pydantic import BaseModel, ConfigDict, Field, field_validator

from c5g_client.interpolators import InterpolatorName
from measurement.study.target_stream import SYNTHETIC_DEFAULT_S
from teleop_cli.flags import Flag, Nested
from teleop_server.filters.one_euro import OneEuroParameters, WristOneEuroParameters
from teleop_server.filters.value_filter import FilterName, FilterSettings

DEFAULT_PERIOD_S = 0.002
DEFAULT_NOISE_MM = (0.0, 10.0)
StudyFeedforward = Literal["none", "velocity"]
"""The client's feed-forward choices that say what they do (its default "auto" is "velocity"
with Ruckig)."""
STUDY_FEEDFORWARD: tuple[StudyFeedforward, ...] = typing.get_args(StudyFeedforward)
Wrist = Literal["continuous", "thesis"]

_WINDOW = FilterSettings.model_fields["window"]
_WINDOW_BOUNDS = tuple(m for m in _WINDOW.metadata if isinstance(m, annotated_types.BaseMetadata))
"""The server's bounds of the moving average's n (`FilterSettings.window`), checked here too."""


class StudyConfig(BaseModel):
    """Everything a `c5g-compare-interpolators` run needs: its flags and its `--config` file."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    source: Annotated[tuple[str, ...], Flag(metavar="SPEC", repeatable=True)] = Field(
        default=(),
        description="synthetic, FILE.jsonl, FILE.bvh, a video, a folder of images or camera[:N] "
        "(with --duration); repeatable (default: the bundled motion capture and the synthetic "
        "operator)",
    )
    noise_mm: Annotated[tuple[Annotated[float, Field(ge=0.0)], ...], Flag(metavar="SIGMA")] = Field(
        default=DEFAULT_NOISE_MM,
        description="the synthetic operator's sensor noise, one run each",
    )
    filter: Annotated[tuple[FilterName, ...], Flag(repeatable=True)] = Field(
        default=(), description="filters to combine (repeatable)"
    )
    interpolator: Annotated[tuple[InterpolatorName, ...], Flag(repeatable=True)] = Field(
        default=(), description="interpolators to combine (repeatable)"
    )
    feedforward: Annotated[tuple[StudyFeedforward, ...], Flag(repeatable=True)] = Field(
        default=(), description="feed-forward to combine (repeatable; Ruckig only)"
    )
    wrist: Wrist = Field(default="continuous", description="the server's wrist")
    wrist_singular_deg: Annotated[float, Flag(metavar="DEG")] = Field(
        default=10.0,
        ge=0.0,
        le=45.0,
        description="the continuous wrist's singular band, and the band of the wrist figures",
    )
    filter_window: Annotated[int, Flag(name="--filter-window", metavar="N"), *_WINDOW_BOUNDS] = (
        Field(default=_WINDOW.default, description="the moving average's n")
    )
    one_euro: Annotated[OneEuroParameters, Nested(prefix="one-euro")] = Field(
        default_factory=OneEuroParameters
    )
    one_euro_wrist: Annotated[WristOneEuroParameters, Nested(prefix="one-euro-wrist")] = Field(
        default_factory=WristOneEuroParameters
    )
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None,
        gt=0.0,
        description="seconds of each source (default: the whole recording; "
        f"{SYNTHETIC_DEFAULT_S:g} s of the synthetic operator)",
    )
    period_ms: Annotated[float, Flag(metavar="MS")] = Field(
        default=DEFAULT_PERIOD_S * 1e3, gt=0.0, description="client period"
    )
    json_path: Annotated[Path | None, Flag(name="--json", metavar="FILE")] = Field(
        default=None, description="write the rows here"
    )
    plot_path: Annotated[Path | None, Flag(name="--plot", metavar="FILE.png")] = Field(
        default=None, description="joint 1: the operator and every row's command over time"
    )

    @field_validator("noise_mm")
    @classmethod
    def _one_run_at_least(cls, noise_mm: tuple[float, ...]) -> tuple[float, ...]:
        if not noise_mm:
            raise ValueError("give at least one sigma")
        return noise_mm

    def filter_settings(self, kind: FilterName) -> FilterSettings:
        """The server's filter `kind` with the parameters of this configuration."""
        return FilterSettings(
            kind=kind,
            window=self.filter_window,
            one_euro=self.one_euro,
            one_euro_wrist=self.one_euro_wrist,
        )
