"""The record of one finished episode: what a teacher sees.

Each step's `info` dict from the env carries the privileged truth below (positions in metres,
world frame; axes are unit vectors in the world frame; the contact geometry is in the fingertip
frame, see `custom_behaviors.contact`). `EpisodeRecord` stacks it into arrays of length T, the
number of steps, so step t's entries describe the state the t-th action led to.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

# The contact geometry fields and their widths (0: one value per step). A record built without
# them holds zeros: no contact measured.
CONTACT_FIELDS: dict[str, int] = {"contact_point": 3, "contact_normal": 3, "contact_force": 0}

# Keys of the per-step info dict, with their meaning. The env fills them; teachers read them.
INFO_FIELDS: dict[str, str] = {
    "ee_position": "tool centre point (URDF frame panda_hand_tcp), metres, world frame, (3,)",
    "fingertip_position": "midpoint of the two fingertip pads' ends, metres, world frame, (3,)",
    "approach_axis": "gripper z axis (from the hand toward the fingertips), world frame, (3,)",
    "gripper_x_axis": "gripper x axis (normal to the fingers' flat faces), world frame, (3,)",
    "gripper_y_axis": "gripper y axis (the fingers' opening direction), world frame, (3,)",
    "button_position": "centre of the button cap's top face at rest, metres, world frame, (3,)",
    "press_depth": "how far the cap is pushed down from rest, metres, >= 0",
    "fingertip_contact": "a fingertip pad pushes the cap along the gripper's approach axis "
    "(derived from the finger links' contact normal: custom_behaviors.contact)",
    "side_contact": "some other part of the hand or fingers touches the cap (derived: "
    "custom_behaviors.contact)",
    "contact_point": "force-weighted mean point of the robot's contact with the cap, metres, "
    "fingertip frame (gripper axes, origin at fingertip_position; -z is the distance back from "
    "the fingertips), (3,); zeros without contact",
    "contact_normal": "force-weighted mean direction the cap pushes the robot with, unit, "
    "fingertip frame ((0, 0, -1): straight back along the fingers), (3,); zeros without contact",
    "contact_force": "sum of the contact points' normal forces, newtons, >= 0; 0 without contact",
    "touching_links": "names (URDF) of the robot links touching the cap",
    "is_success": "the cap is pushed past the task's success depth",
    "joint_positions": "the robot's joint angles, radians, in the order of robot.joint_names",
}


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode as arrays over its T steps (row t: after the t-th action)."""

    observations: np.ndarray  # (T, obs_dim) observation after each step
    actions: np.ndarray  # (T, act_dim) action taken at each step, in [-1, 1]
    ee_position: np.ndarray  # (T, 3) metres, world
    fingertip_position: np.ndarray  # (T, 3) metres, world
    approach_axis: np.ndarray  # (T, 3) unit, world
    gripper_x_axis: np.ndarray  # (T, 3) unit, world
    gripper_y_axis: np.ndarray  # (T, 3) unit, world
    button_position: np.ndarray  # (T, 3) metres, world
    press_depth: np.ndarray  # (T,) metres
    fingertip_contact: np.ndarray  # (T,) bool
    side_contact: np.ndarray  # (T,) bool
    is_success: np.ndarray  # (T,) bool
    touching_links: tuple[tuple[str, ...], ...] = ()  # per step
    # (T, n_joints) radians in robot.joint_names order; (0, 0) for records built without them.
    joint_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    # Contact geometry (custom_behaviors.contact): fingertip frame; zeros at steps without
    # contact, and at every step of a record built without it.
    contact_point: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (T, 3) metres
    contact_normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (T, 3) unit
    contact_force: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (T,) newtons

    def __post_init__(self) -> None:
        steps = len(self)
        for name, width in CONTACT_FIELDS.items():
            if np.size(getattr(self, name)) == 0 and steps:
                shape = (steps, width) if width else (steps,)
                object.__setattr__(self, name, np.zeros(shape))

    def __len__(self) -> int:
        return int(self.actions.shape[0])

    @property
    def success(self) -> bool:
        """The metric 'success': the button was pressed at some step of the episode."""
        return bool(np.any(self.is_success))

    @classmethod
    def from_steps(
        cls,
        observations: Sequence[np.ndarray],
        actions: Sequence[np.ndarray],
        infos: Sequence[Mapping[str, Any]],
    ) -> EpisodeRecord:
        """Stack per-step observations, actions and env info dicts into one record."""
        if not (len(observations) == len(actions) == len(infos)) or not infos:
            raise ValueError(
                f"an episode needs as many observations ({len(observations)}), actions "
                f"({len(actions)}) and infos ({len(infos)}), and at least one step"
            )
        arrays: dict[str, Any] = {
            "observations": np.asarray(observations, dtype=np.float32),
            "actions": np.asarray(actions, dtype=np.float32),
            "touching_links": tuple(tuple(info["touching_links"]) for info in infos),
        }
        for entry in fields(cls):
            if entry.name in arrays or (
                entry.name in CONTACT_FIELDS and entry.name not in infos[0]
            ):
                continue  # a robot whose info lacks contact geometry: the record's zeros
            dtype = (
                bool
                if entry.name in ("fingertip_contact", "side_contact", "is_success")
                else np.float64
            )
            arrays[entry.name] = np.asarray([info[entry.name] for info in infos], dtype=dtype)
        return cls(**arrays)
