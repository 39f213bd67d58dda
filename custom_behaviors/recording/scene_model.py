"""What a recording needs to draw an episode's world: the robot's URDF and the task's shapes.

A task describes the bodies it adds to the scene as `SceneShape`s (`Task.scene_shapes`), so a
viewer draws the task as the task built it, without knowing the task. A shape is fixed in the
world, or follows a per-step field of the episode record (`custom_behaviors.episode.INFO_FIELDS`):
`anchor` names a (T, 3) position its centre is offset from, `sink` a (T,) depth in metres it
moves down by (a button cap under a press).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from custom_behaviors.episode import INFO_FIELDS, EpisodeRecord

ShapeKind = Literal["box", "cylinder"]
_SIZE_LENGTHS = {"box": 3, "cylinder": 2}  # box: half extents x, y, z; cylinder: radius, length


@dataclass(frozen=True)
class SceneShape:
    """One solid a task puts in the scene, for viewers only (metres, world frame, z up)."""

    name: str  # entity name under the scene, e.g. "table" or "button/cap"
    kind: ShapeKind
    size: tuple[float, ...]  # box: half extents (x, y, z); cylinder (axis z): (radius, length)
    center: tuple[float, float, float]  # world position, or offset from `anchor` if it is set
    rgb: tuple[int, int, int]
    anchor: str | None = None  # an EpisodeRecord field (T, 3) the centre is offset from
    sink: str | None = None  # an EpisodeRecord field (T,): metres the shape moves down by

    def __post_init__(self) -> None:
        if self.kind not in _SIZE_LENGTHS:
            raise ValueError(
                f"scene shape {self.name!r}: kind {self.kind!r} "
                f"is not one of {tuple(_SIZE_LENGTHS)}"
            )
        if len(self.size) != _SIZE_LENGTHS[self.kind]:
            raise ValueError(
                f"scene shape {self.name!r}: a {self.kind} takes "
                f"{_SIZE_LENGTHS[self.kind]} sizes, got {self.size}"
            )
        for role, field in (("anchor", self.anchor), ("sink", self.sink)):
            if field is not None and field not in INFO_FIELDS:
                raise ValueError(
                    f"scene shape {self.name!r}: {role} {field!r} is not an episode field"
                )

    def centers(self, episode: EpisodeRecord) -> np.ndarray:
        """(T, 3) centre at each step of `episode`."""
        centers = np.tile(np.asarray(self.center, dtype=np.float64), (len(episode), 1))
        if self.anchor is not None:
            centers += np.asarray(getattr(episode, self.anchor), dtype=np.float64)
        if self.sink is not None:
            centers[:, 2] -= np.asarray(getattr(episode, self.sink), dtype=np.float64)
        return centers


def shapes_to_json(shapes: Sequence[SceneShape]) -> str:
    """The shapes as JSON text (for a recording's sidecar)."""
    return json.dumps([asdict(shape) for shape in shapes])


def shapes_from_json(text: str) -> tuple[SceneShape, ...]:
    """Shapes written by `shapes_to_json`."""
    return tuple(
        SceneShape(
            **{
                **entry,
                "size": tuple(entry["size"]),
                "center": tuple(entry["center"]),
                "rgb": tuple(entry["rgb"]),
            }
        )
        for entry in json.loads(text)
    )


@dataclass(frozen=True)
class SceneModel:
    """Everything a recording draws besides the episode itself."""

    urdf_path: str  # the URDF the simulator loaded (mesh paths absolute)
    joint_names: tuple[str, ...]  # URDF names of the joints in `episode.joint_positions`' columns
    robot_base_position: np.ndarray  # (3,) where the URDF's root link sits, metres, world frame
    task_shapes: tuple[SceneShape, ...] = ()
