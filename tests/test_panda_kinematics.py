"""Pinocchio and PyBullet read one URDF: their link poses must agree."""

from __future__ import annotations

import numpy as np
import pytest

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.robots.panda import tilted_gripper
from custom_behaviors.robots.panda_kinematics import PandaKinematics

LINKS = (
    "panda_link3",
    "panda_link5",
    "panda_link7",
    "panda_hand",
    "panda_hand_tcp",
    "panda_leftfinger",
)


def test_pinocchio_matches_pybullet_link_poses(env: RobotTaskEnv) -> None:
    client, body = env.sim.client, env.sim.bodies["panda"]
    joints, links = env.sim.joint_indices("panda"), env.sim.link_indices("panda")
    kinematics = PandaKinematics(env.robot.base_position)
    rng = np.random.default_rng(0)
    for _ in range(25):
        q = rng.uniform(kinematics.lower_limits, kinematics.upper_limits)
        for name, angle in zip(PandaKinematics.ARM_JOINTS, q):
            client.resetJointState(body, joints[name], angle)
        kinematics.update(q)
        for link in LINKS:
            state = client.getLinkState(body, links[link], computeForwardKinematics=True)
            pose = kinematics.pose(kinematics.frame_id(link))
            rotation = np.array(client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            np.testing.assert_allclose(pose.position, state[4], atol=1e-5, err_msg=link)
            np.testing.assert_allclose(pose.rotation, rotation, atol=1e-5, err_msg=link)
    env.reset(seed=0)


def test_unknown_frame_is_named() -> None:
    with pytest.raises(KeyError, match="panda_nose"):
        PandaKinematics(np.zeros(3)).frame_id("panda_nose")


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_controller_tracks_commanded_translation(env: RobotTaskEnv, axis: int) -> None:
    _, info = env.reset(seed=1)
    start = info["ee_position"].copy()
    action = np.zeros(4, dtype=np.float32)
    action[axis] = -0.5 if axis == 2 else 0.5
    for _ in range(6):
        _, _, _, _, info = env.step(action)
    moved = info["ee_position"] - start
    expected = 6 * 0.5 * env.robot.max_step
    assert abs(abs(moved[axis]) - expected) < 0.2 * expected, moved
    others = np.delete(moved, axis)
    assert np.all(np.abs(others) < 0.01), moved
    assert np.degrees(np.arccos(-info["approach_axis"][2])) < 3.0


def test_controller_tracks_commanded_tilt(env: RobotTaskEnv) -> None:
    _, info = env.reset(seed=2)
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32))
    horizontal = tilted_gripper(np.pi / 2)
    np.testing.assert_allclose(info["approach_axis"], horizontal[:, 2], atol=0.03)
    np.testing.assert_allclose(info["gripper_y_axis"], horizontal[:, 1], atol=0.03)
