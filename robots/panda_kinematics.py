"""Pinocchio kinematics of the Panda: frame poses and frame Jacobians by URDF name."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio

from custom_behaviors.robots.panda_urdf import panda_urdf_text


class FramePose(NamedTuple):
    position: np.ndarray  # (3,) metres, world frame
    rotation: np.ndarray  # (3, 3) frame axes as columns, world frame


class PandaKinematics:
    """Forward kinematics and Jacobians of the Panda arm, from the shared URDF text.

    Configurations are the 7 arm joint angles (radians); the fingers are held closed.
    The robot's base is at `base_position` (metres, world frame), unrotated.
    """

    ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))

    def __init__(self, base_position: np.ndarray) -> None:
        self.model = pinocchio.buildModelFromXML(panda_urdf_text())
        self.data = self.model.createData()
        self.base_position = np.asarray(base_position, dtype=float)
        # Pinocchio orders q by joint; the arm joints come first, the two fingers after.
        self._arm_q_index = [
            self.model.joints[self.model.getJointId(n)].idx_q for n in self.ARM_JOINTS
        ]
        self._arm_v_index = [
            self.model.joints[self.model.getJointId(n)].idx_v for n in self.ARM_JOINTS
        ]
        self._q = pinocchio.neutral(self.model)
        self.lower_limits = self.model.lowerPositionLimit[self._arm_q_index].copy()
        self.upper_limits = self.model.upperPositionLimit[self._arm_q_index].copy()
        self.velocity_limits = self.model.velocityLimit[self._arm_v_index].copy()

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise KeyError(f"the Panda URDF has no frame {name!r}")
        return self.model.getFrameId(name)

    def update(self, arm_q: np.ndarray) -> None:
        """Compute all frame placements and joint Jacobians for one configuration."""
        self._q[self._arm_q_index] = arm_q
        pinocchio.computeJointJacobians(self.model, self.data, self._q)
        pinocchio.updateFramePlacements(self.model, self.data)

    def pose(self, frame_id: int) -> FramePose:
        """Pose of a frame after `update()`."""
        placement = self.data.oMf[frame_id]
        return FramePose(placement.translation + self.base_position, placement.rotation.copy())

    def jacobian(self, frame_id: int) -> np.ndarray:
        """(6, 7) Jacobian of the frame's linear then angular velocity, world-aligned axes."""
        full = pinocchio.getFrameJacobian(
            self.model, self.data, frame_id, pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return full[:, self._arm_v_index]
