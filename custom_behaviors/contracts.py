"""The roles that share one simulation: a Robot and a Task, joined by the env.

The env calls, in order: `load(sim)` once when it builds the scene (before the world's state
is saved); at every reset, after restoring that state, `task.reset(rng)` then
`robot.reset(rng)`; at every step `robot.set_action(action)`, the simulation's step, then
`robot.observe()` and `task.observe(tool)`. Neither role reaches inside the other: the task
sees the robot only through `ToolState`, the robot sees the task only through the body and
link the task names as its contact target.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces

from custom_behaviors.recording.scene_model import SceneShape
from custom_behaviors.sim import Simulation


@dataclass(frozen=True)
class ToolState:
    """The gripper after a step: metres and unit axes, world frame."""

    ee_position: np.ndarray
    fingertip_position: np.ndarray
    approach_axis: np.ndarray
    gripper_x_axis: np.ndarray
    gripper_y_axis: np.ndarray


@dataclass(frozen=True)
class ContactReport:
    """Which robot links touch the task's contact target, and how.

    The geometry is in the fingertip frame (the gripper's axes, origin at the fingertips; see
    `custom_behaviors.contact`, which also derives the booleans). A robot that does not measure
    it leaves the zeros, which read as no contact.
    """

    touching_links: tuple[str, ...]
    fingertip_contact: bool
    side_contact: bool
    point: np.ndarray = field(default_factory=lambda: np.zeros(3))  # metres, fingertip frame
    normal: np.ndarray = field(default_factory=lambda: np.zeros(3))  # unit, fingertip frame
    force: float = 0.0  # newtons, the sum of the normal forces, mean over the control step


class Robot(ABC):
    """A robot: owns its action space and turns actions into joint motion."""

    action_space: spaces.Box
    observation_labels: tuple[str, ...]
    joint_names: tuple[str, ...]  # URDF names of the joints `joint_positions` reports

    @abstractmethod
    def urdf_path(self) -> str:
        """The URDF the simulator loads, for viewers that draw the robot."""

    @abstractmethod
    def joint_positions(self) -> np.ndarray:
        """Joint angles after the last `observe()`, radians, in `joint_names` order."""

    @abstractmethod
    def load(self, sim: Simulation) -> None:
        """Add the robot to the scene. Called once, before the world's state is saved."""

    @abstractmethod
    def reset(self, rng: np.random.Generator) -> None:
        """Put the robot in its start posture. Called at every env reset, after the restore."""

    @abstractmethod
    def set_action(self, action: np.ndarray) -> None:
        """Command joint motion for one control step. Called before the simulation steps."""

    @abstractmethod
    def observe(self) -> tuple[np.ndarray, ToolState]:
        """Read the robot after a step: its observation entries and its tool's state."""

    @abstractmethod
    def contacts(self, body: str, link: int) -> ContactReport:
        """Classify the robot's contacts with one link of another body."""


class Task(ABC):
    """A task: owns its scene, its reset sampling and its success test."""

    observation_labels: tuple[str, ...]

    @abstractmethod
    def load(self, sim: Simulation) -> None:
        """Add the task's bodies to the scene. Called once, before the world's state is saved."""

    @abstractmethod
    def reset(self, rng: np.random.Generator) -> None:
        """Sample the task's layout. Called at every env reset, after the restore."""

    @abstractmethod
    def observe(self, tool: ToolState) -> np.ndarray:
        """The task's observation entries after a step, given the robot's tool."""

    @property
    @abstractmethod
    def contact_target(self) -> tuple[str, int]:
        """(body name, link index) whose contacts with the robot the env reports."""

    @abstractmethod
    def info(self) -> dict[str, Any]:
        """Task entries of the step's info (see custom_behaviors.episode.INFO_FIELDS)."""

    @abstractmethod
    def is_success(self) -> bool:
        """The task's own success test after a step."""

    def scene_shapes(self) -> tuple[SceneShape, ...]:
        """The bodies `load` adds, as shapes a viewer draws; by default none (the arm alone)."""
        return ()
