"""Cartesian end-effector control: a pose target turned into joint targets.

Damped least squares on Pinocchio's frame Jacobian (Wampler 1986; Buss 2004, "Introduction to
inverse kinematics with Jacobian transpose, pseudoinverse and damped least squares"), with a
null-space pull toward a rest posture so the redundant 7th degree of freedom does not drift.
"""

from __future__ import annotations

import numpy as np
import pinocchio

from custom_behaviors.robots.panda_kinematics import PandaKinematics


class CartesianController:
    """Joint targets that move a frame toward a target pose.

    Args:
        kinematics: the arm's Pinocchio model.
        frame: URDF name of the controlled frame.
        rest_posture: (7,) radians, the null-space attractor.
        control_period: seconds per control step; joint steps are capped to what the joints'
            velocity limits allow in that time.
        damping: DLS damping (metres / radians); larger is smoother near singularities.
        iterations: Gauss-Newton iterations per call; 2-3 reach millimetres per step.
    """

    def __init__(
        self,
        kinematics: PandaKinematics,
        frame: str,
        rest_posture: np.ndarray,
        control_period: float,
        damping: float = 0.05,
        nullspace_gain: float = 0.2,
        iterations: int = 2,
        limit_margin: float = 0.02,
    ) -> None:
        self.kinematics = kinematics
        self.frame_id = kinematics.frame_id(frame)
        self.rest_posture = np.asarray(rest_posture, dtype=float)
        self.damping = damping
        self.nullspace_gain = nullspace_gain
        self.iterations = iterations
        # Keep joint targets a little inside the limits so the motors never push against them.
        self.lower = kinematics.lower_limits + limit_margin
        self.upper = kinematics.upper_limits - limit_margin
        self.max_joint_step = kinematics.velocity_limits * control_period
        # Constant matrices of every call, built once (a step calls this once per env step).
        self._damping_sq = self.damping**2 * np.eye(6)
        self._conditioning = 1e-6 * np.eye(6)
        self._identity = np.eye(7)

    def joint_targets(
        self, arm_q: np.ndarray, target_position: np.ndarray, target_rotation: np.ndarray
    ) -> np.ndarray:
        """(7,) joint angles (radians) whose frame pose is as near the target as one step allows."""
        q = np.asarray(arm_q, dtype=float).copy()
        start = q.copy()
        for _ in range(self.iterations):
            self.kinematics.update(q)
            pose = self.kinematics.pose(self.frame_id)
            error = np.concatenate(
                [target_position - pose.position, pinocchio.log3(target_rotation @ pose.rotation.T)]
            )
            jacobian = self.kinematics.jacobian(self.frame_id)
            jjt = jacobian @ jacobian.T
            step = jacobian.T @ np.linalg.solve(jjt + self._damping_sq, error)
            # Projector onto the Jacobian's null space (a whisker of damping for conditioning).
            nullspace = self._identity - jacobian.T @ np.linalg.solve(
                jjt + self._conditioning, jacobian
            )
            step += nullspace @ (self.nullspace_gain * (self.rest_posture - q))
            q = np.clip(q + step, self.lower, self.upper)
        q = start + np.clip(q - start, -self.max_joint_step, self.max_joint_step)
        return np.clip(q, self.lower, self.upper)
