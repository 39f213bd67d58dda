"""The gymnasium env that joins a robot and a task on one PyBullet simulation.

`RobotTaskEnv` is generic over both (panda-gym's `RobotTaskEnv` is the model): any registered
robot and task, by name or spec. Registered as ``custom_behaviors/PushButton-v0`` with the Panda
and PushButton. Episodes have a fixed length and never stop early on success, so every
trajectory a teacher scores has the same number of steps. The reward is the task's sparse
success (1 when pressed, else 0): the reward that a learned reward replaces. Observations are
the robot's entries followed by the task's, labelled in `observation_labels` (units in the
robot's and task's docstrings).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from custom_behaviors import registry
from custom_behaviors.contracts import Robot, Task
from custom_behaviors.sim import Simulation

# PyBullet's default 240 Hz keeps the 20 g cap's contacts stable; 10 substeps make a 24 Hz
# control rate, so a 100-step episode is 4.2 s of robot time.
TIMESTEP = 1.0 / 240.0
SUBSTEPS = 10
EPISODE_LENGTH = 100  # control steps per episode, unless a caller asks for others


class RobotTaskEnv(gym.Env):
    """A robot and a task on one simulation, with the gymnasium API.

    Args:
        robot: registered robot name or 'module:Class' spec.
        task: registered task name or spec.
        episode_length: control steps per episode (truncation, never termination).
        render_mode: None or "rgb_array" (PyBullet's CPU renderer, works headless).
        robot_kwargs, task_kwargs: passed to the robot's and task's constructors.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": int(round(1.0 / (TIMESTEP * SUBSTEPS))),
    }

    def __init__(
        self,
        robot: str = "panda",
        task: str = "push_button",
        episode_length: int = EPISODE_LENGTH,
        render_mode: str | None = None,
        timestep: float = TIMESTEP,
        substeps: int = SUBSTEPS,
        robot_kwargs: dict[str, Any] | None = None,
        task_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if episode_length < 1:
            raise ValueError(f"episode_length must be >= 1, got {episode_length}")
        self.render_mode = render_mode
        self.episode_length = episode_length
        self.sim = Simulation(timestep, substeps)
        self.robot: Robot = registry.load("robots", robot)(**(robot_kwargs or {}))
        self.task: Task = registry.load("tasks", task)(**(task_kwargs or {}))
        with self.sim.no_rendering():
            self.task.load(self.sim)
            self.robot.load(self.sim)
        self.sim.save_state()
        self.action_space = self.robot.action_space
        self.observation_labels = self.robot.observation_labels + self.task.observation_labels
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(len(self.observation_labels),), dtype=np.float32
        )
        self._steps = 0

    @property
    def elapsed_steps(self) -> int:
        """Control steps taken since the last reset."""
        return self._steps

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.sim.restore_state()
        self.task.reset(self.np_random)
        self.robot.reset(self.np_random)
        self._steps = 0
        observation, info = self._observe()
        return observation, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = self._checked(action)
        self.robot.set_action(action)
        self.sim.step()
        self._steps += 1
        observation, info = self._observe()
        reward = float(info["is_success"])
        truncated = self._steps >= self.episode_length
        return observation, reward, False, truncated, info

    def _checked(self, action: np.ndarray) -> np.ndarray:
        array = np.asarray(action, dtype=np.float64)
        if array.shape != self.action_space.shape:
            raise ValueError(
                f"action has shape {array.shape}; expected {self.action_space.shape} "
                f"with entries in [-1, 1]"
            )
        if not np.all(np.isfinite(array)):
            raise ValueError(
                f"action {array.tolist()} has NaN or infinite entries; "
                f"expected finite values in [-1, 1]"
            )
        return np.clip(array, -1.0, 1.0)

    def _observe(self) -> tuple[np.ndarray, dict[str, Any]]:
        robot_observation, tool = self.robot.observe()
        task_observation = self.task.observe(tool)
        contacts = self.robot.contacts(*self.task.contact_target)
        info = {
            "ee_position": tool.ee_position,
            "fingertip_position": tool.fingertip_position,
            "approach_axis": tool.approach_axis,
            "gripper_x_axis": tool.gripper_x_axis,
            "gripper_y_axis": tool.gripper_y_axis,
            "touching_links": contacts.touching_links,
            "fingertip_contact": contacts.fingertip_contact,
            "side_contact": contacts.side_contact,
            "contact_point": contacts.point,
            "contact_normal": contacts.normal,
            "contact_force": contacts.force,
            "joint_positions": self.robot.joint_positions(),
            **self.task.info(),
        }
        observation = np.concatenate([robot_observation, task_observation]).astype(np.float32)
        return observation, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self.sim.render(480, 360, target=(0.45, 0.0, 0.1))

    def close(self) -> None:
        self.sim.close()
