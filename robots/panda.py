"""The Franka Panda with Cartesian end-effector actions.

Default action (4,) in [-1, 1]: TCP translation x, y, z (world frame, up to `max_step` metres
per control step) and a tilt rate (up to `max_tilt_step` radians per step) that turns the
gripper from pointing straight down (tilt 0) to lying parallel to the table with its fingers
pointing to the robot's right, -y (tilt pi/2). The fingers' opening axis stays along world x,
so a horizontal gripper's fingers lie side by side and their underside can press.
With `rotation="full"` the action is (6,): translation plus a rotation vector in the world
frame (up to `max_tilt_step` radians per step), for policies that need every orientation.
The gripper stays closed.

`PandaWristForce` is the same arm with a force sensor at its wrist, as a real Panda estimates
the external force on its hand: three more observation entries, so that a policy and a reward
learned on the state can tell a light push from a hard one (at the cap's 12 mm stop the pose is
the same for 5 N and 60 N).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import pinocchio
from gymnasium import spaces

from custom_behaviors.contact import summarize_contacts
from custom_behaviors.contracts import ContactReport, Robot, ToolState
from custom_behaviors.robots.cartesian_controller import CartesianController
from custom_behaviors.robots.panda_kinematics import PandaKinematics
from custom_behaviors.robots.panda_urdf import panda_urdf_path
from custom_behaviors.sim import Simulation

TCP_FRAME = "panda_hand_tcp"
FINGER_LINKS = ("panda_leftfinger", "panda_rightfinger")
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
HAND_LINKS = ("panda_hand", *FINGER_LINKS)  # what a wrist sensor feels: the links beyond it
FORCE_UNIT_N = 10.0  # the sensed force is observed in tens of newtons ...
FORCE_RANGE_N = 100.0  # ... each axis clipped to this (a scripted hard press holds ~190 N)
# End of the rubber fingertip pad along the finger frame's z axis: the pad box is centred at
# 45.25 mm and is 18.5 mm tall in the URDF's collision geometry.
FINGER_PAD_END = 0.04525 + 0.0185 / 2
# The gripper pointing straight down, fingers opening along world x (columns: x, y, z axes).
# Tilting about the opening axis keeps both fingers at one height. Toward -y (not +x) because
# the Panda's wrist reaches every button place that way without hitting its joint limits.
GRIPPER_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
# Posture the null space is pulled toward: Franka's "ready" pose, elbow up; its hand is
# GRIPPER_DOWN.
READY_POSTURE = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def tilted_gripper(tilt: float) -> np.ndarray:
    """Gripper axes (columns) after tilting `tilt` radians from down toward -y, about world -x."""
    c, s = np.cos(tilt), np.sin(tilt)
    about_minus_x = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]).T
    return about_minus_x @ GRIPPER_DOWN


def tilt_of(approach_axis: np.ndarray) -> float:
    """Tilt (radians) of an approach axis: 0 pointing down, pi/2 pointing -y."""
    return float(np.arctan2(-approach_axis[1], -approach_axis[2]))


class Panda(Robot):
    """Franka Panda from example-robot-data's URDF, PyBullet body and Pinocchio model in one.

    Args:
        base_position: robot base, metres, world frame.
        rotation: "tilt" (4-D action) or "full" (6-D action), see the module docstring.
        max_step: metres of TCP translation per control step at action 1.
        max_tilt_step: radians of rotation per control step at action 1.
        workspace_low, workspace_high: box (metres, world) the TCP target is clipped to.
        start_position: TCP position at reset (metres, world), gripper pointing down.
    """

    def __init__(
        self,
        base_position: tuple[float, float, float] = (0.0, 0.0, 0.0),
        rotation: Literal["tilt", "full"] = "tilt",
        max_step: float = 0.03,
        max_tilt_step: float = 0.15,
        workspace_low: tuple[float, float, float] = (0.2, -0.4, 0.015),
        workspace_high: tuple[float, float, float] = (0.8, 0.4, 0.5),
        start_position: tuple[float, float, float] = (0.4, 0.0, 0.3),
    ) -> None:
        if rotation not in ("tilt", "full"):
            raise ValueError(f"rotation must be 'tilt' or 'full', got {rotation!r}")
        self.rotation = rotation
        self.base_position = np.asarray(base_position, dtype=float)
        self.max_step = max_step
        self.max_tilt_step = max_tilt_step
        self.workspace_low = np.asarray(workspace_low, dtype=float)
        self.workspace_high = np.asarray(workspace_high, dtype=float)
        self.start_position = np.asarray(start_position, dtype=float)
        self.action_space = spaces.Box(
            -1.0, 1.0, shape=(4 if rotation == "tilt" else 6,), dtype=np.float32
        )
        self.observation_labels = (
            "tcp_x",
            "tcp_y",
            "tcp_z",  # metres, world
            "approach_x",
            "approach_y",
            "approach_z",  # unit gripper z axis, world
            "opening_x",
            "opening_y",
            "opening_z",  # unit gripper y axis, world
            "tcp_vx",
            "tcp_vy",
            "tcp_vz",  # metres / second, world
            *(f"joint{i}" for i in range(1, 8)),  # radians
        )
        self.kinematics = PandaKinematics(self.base_position)
        self._tcp = self.kinematics.frame_id(TCP_FRAME)
        self._fingers = [self.kinematics.frame_id(name) for name in FINGER_LINKS]
        self._q = np.zeros(7)
        self._qd = np.zeros(7)
        self._tool: ToolState | None = None

    joint_names = PandaKinematics.ARM_JOINTS

    def urdf_path(self) -> str:
        return panda_urdf_path()

    def joint_positions(self) -> np.ndarray:
        return self._q.copy()

    def load(self, sim: Simulation) -> None:
        self.sim = sim
        client = sim.client
        body = sim.load_urdf("panda", panda_urdf_path(), self.base_position, fixed=True)
        joints = sim.joint_indices("panda")
        links = sim.link_indices("panda")
        self._arm = [joints[name] for name in PandaKinematics.ARM_JOINTS]
        self._finger_joints = [joints[name] for name in FINGER_JOINTS]
        self._link_names = {index: name for name, index in links.items()}
        self._finger_link_indices = {links[name] for name in FINGER_LINKS}
        self._efforts = [client.getJointInfo(body, j)[10] for j in self._arm]
        # Twice PyBullet's default gain: the TCP then covers ~85% of a commanded step within the
        # step (measured), where higher gains overshoot vertically under gravity.
        self._gains = [0.2] * len(self._arm)
        self.controller = CartesianController(
            self.kinematics, TCP_FRAME, READY_POSTURE, control_period=sim.control_period
        )
        self.start_posture = self._solve_posture(self.start_position, GRIPPER_DOWN)
        for joint, angle in zip(self._arm, self.start_posture):
            client.resetJointState(body, joint, angle)
        for joint in self._finger_joints:
            client.resetJointState(body, joint, 0.0)
        client.setJointMotorControlArray(
            body,
            self._finger_joints,
            client.POSITION_CONTROL,
            targetPositions=[0.0, 0.0],
            forces=[50.0, 50.0],
        )

    def _solve_posture(self, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """Joint angles placing the TCP at a pose, by iterating the controller from READY."""
        solver = CartesianController(self.kinematics, TCP_FRAME, READY_POSTURE, control_period=10.0)
        q = READY_POSTURE.copy()
        for _ in range(100):
            q = solver.joint_targets(q, position, rotation)
        return q

    def reset(self, rng: np.random.Generator) -> None:
        # restoreState brings back joint states but not motor targets: hold the start posture.
        self._command(self.start_posture)

    def _command(self, arm_targets: np.ndarray) -> None:
        client = self.sim.client
        client.setJointMotorControlArray(
            self.sim.bodies["panda"],
            self._arm,
            client.POSITION_CONTROL,
            targetPositions=arm_targets.tolist(),
            forces=self._efforts,
            positionGains=self._gains,
        )

    def set_action(self, action: np.ndarray) -> None:
        if self._tool is None:
            raise RuntimeError("set_action() before observe(): reset the env first")
        tool = self._tool
        position = np.clip(
            tool.ee_position + action[:3] * self.max_step, self.workspace_low, self.workspace_high
        )
        current = np.column_stack([tool.gripper_x_axis, tool.gripper_y_axis, tool.approach_axis])
        if self.rotation == "tilt":
            tilt = np.clip(
                tilt_of(tool.approach_axis) + action[3] * self.max_tilt_step, 0.0, np.pi / 2
            )
            rotation = tilted_gripper(tilt)
        else:
            rotation = (
                pinocchio.exp3(np.asarray(action[3:6], dtype=float) * self.max_tilt_step) @ current
            )
        self._command(self.controller.joint_targets(self._q, position, rotation))

    def observe(self) -> tuple[np.ndarray, ToolState]:
        states = self.sim.client.getJointStates(self.sim.bodies["panda"], self._arm)
        self._q = np.array([state[0] for state in states])
        self._qd = np.array([state[1] for state in states])
        self.kinematics.update(self._q)
        tcp = self.kinematics.pose(self._tcp)
        velocity = self.kinematics.jacobian(self._tcp)[:3] @ self._qd
        finger_ends = [
            pose.position + FINGER_PAD_END * pose.rotation[:, 2]
            for pose in (self.kinematics.pose(frame) for frame in self._fingers)
        ]
        self._tool = ToolState(
            ee_position=tcp.position,
            fingertip_position=np.mean(finger_ends, axis=0),
            approach_axis=tcp.rotation[:, 2],
            gripper_x_axis=tcp.rotation[:, 0],
            gripper_y_axis=tcp.rotation[:, 1],
        )
        observation = np.concatenate(
            [tcp.position, tcp.rotation[:, 2], tcp.rotation[:, 1], velocity, self._q]
        )
        return observation, self._tool

    def contacts(self, body: str, link: int) -> ContactReport:
        if self._tool is None:
            raise RuntimeError("contacts() before observe()")
        step_force, _ = self.sim.step_load("panda", body_b=body, link_b=link)
        return summarize_contacts(
            self.sim.contacts("panda", body, link),
            self._link_names,
            self._finger_link_indices,
            self._tool,
            step_force,
        )


class PandaWristForce(Panda):
    """The Panda with a wrist force sensor: its observation ends with the force that other
    bodies push the hand and fingers with (world frame, tens of newtons, each axis clipped to
    FORCE_RANGE_N), averaged over the control step. The contacts' normal forces only, as
    the teacher's `contact_force` counts them: friction is left out of both."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.observation_labels = (
            *self.observation_labels,
            "hand_force_x",
            "hand_force_y",
            "hand_force_z",  # tens of newtons on the hand, world frame
        )

    def load(self, sim: Simulation) -> None:
        super().load(sim)
        links = sim.link_indices("panda")
        self._hand_links = {links[name] for name in HAND_LINKS}

    def hand_force(self) -> np.ndarray:
        """(3,) newtons that other bodies push the hand and fingers with, world frame: the
        mean over the last control step's substeps, as a sensor filtered to the control rate
        reads it."""
        return self.sim.step_load("panda", links_a=self._hand_links)[1]

    def observe(self) -> tuple[np.ndarray, ToolState]:
        observation, tool = super().observe()
        sensed = np.clip(self.hand_force(), -FORCE_RANGE_N, FORCE_RANGE_N) / FORCE_UNIT_N
        return np.concatenate([observation, sensed]), tool
