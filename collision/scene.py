"""The scene file: the cell's obstacles in the robot base frame (metres), validated with pydantic.

```json
{"obstacles": [
  {"name": "table", "type": "box", "center_m": [x, y, z], "half_extents_m": [a, b, c]},
  {"name": "ball", "type": "sphere", "center_m": [x, y, z], "radius_m": r},
  {"name": "pillar", "type": "capsule", "from_m": [x, y, z], "to_m": [x, y, z], "radius_m": r}
]}
```

Every field is checked (finite numbers, positive sizes, a capsule of non-zero length, unique
names, no unknown keys); a bad file is a `SceneError` naming the file and each bad field.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from collision.errors import SceneError

BUNDLED_SCENE = Path(__file__).resolve().parent / "data" / "example_scene.json"

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
Point = tuple[Finite, Finite, Finite]


class _Obstacle(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(default="", max_length=64)


class Box(_Obstacle):
    type: Literal["box"]
    center_m: Point
    half_extents_m: tuple[Positive, Positive, Positive]


class Sphere(_Obstacle):
    type: Literal["sphere"]
    center_m: Point
    radius_m: Positive


class Capsule(_Obstacle):
    type: Literal["capsule"]
    from_m: Point
    to_m: Point
    radius_m: Positive

    @model_validator(mode="after")
    def _has_a_length(self) -> Capsule:
        if math.dist(self.from_m, self.to_m) <= 0.0:
            raise ValueError("a capsule needs from_m and to_m apart")
        return self

    @property
    def length_m(self) -> float:
        return math.dist(self.from_m, self.to_m)


Obstacle = Annotated[Box | Sphere | Capsule, Field(discriminator="type")]


class Scene(BaseModel):
    """The obstacles; unnamed ones are called after their type and index."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    obstacles: tuple[Obstacle, ...] = ()

    @model_validator(mode="after")
    def _names_are_unique(self) -> Scene:
        named = [
            o if o.name else o.model_copy(update={"name": f"{o.type}_{i}"})
            for i, o in enumerate(self.obstacles)
        ]
        names = [o.name for o in named]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"obstacle names must be unique: {', '.join(duplicates)}")
        object.__setattr__(self, "obstacles", tuple(named))
        return self


def load_scene(path: str | Path | None = None) -> Scene:
    """Read and validate a scene file (None: the bundled example)."""
    file = Path(path) if path is not None else BUNDLED_SCENE
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SceneError(f"{file}: cannot read the scene: {exc.strerror or exc}") from exc
    except json.JSONDecodeError as exc:
        raise SceneError(f"{file}: not valid JSON: {exc}") from exc
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        fields = "; ".join(
            f"{'.'.join(str(p) for p in e['loc']) or 'scene'}: {e['msg']}" for e in exc.errors()
        )
        raise SceneError(f"{file}: {fields}") from exc
