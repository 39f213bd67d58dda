"""The Panda with a wrist force sensor: the same arm and physics, three more observation
entries that read the force on the hand, and runs on it that rank the references on its own
observations."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import (
    LIGHT_PUSH,
    fingertip_press,
    random_actions,
    run_episode,
    side_press,
)
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.reference_ranking import make_reference_ranking
from custom_behaviors.training.run_directory import RunDirectory

FORCE_LABELS = ("hand_force_x", "hand_force_y", "hand_force_z")


@pytest.fixture(scope="module")
def sensing() -> Iterator[RobotTaskEnv]:
    environment = RobotTaskEnv(robot="panda_wrist_force")
    yield environment
    environment.close()


def _sensed_newtons(env: RobotTaskEnv, observations: np.ndarray) -> np.ndarray:
    first = env.observation_labels.index(FORCE_LABELS[0])
    return np.asarray(observations)[:, first : first + 3] * 10.0


def test_the_force_entries_follow_the_robots_own(sensing: RobotTaskEnv) -> None:
    plain = RobotTaskEnv()
    robot_entries = len(plain.robot.observation_labels)
    assert sensing.observation_labels[robot_entries : robot_entries + 3] == FORCE_LABELS
    assert sensing.observation_space.shape == (len(plain.observation_labels) + 3,)
    plain.close()


def test_sensing_changes_no_physics(sensing: RobotTaskEnv) -> None:
    plain = RobotTaskEnv()
    with_sensor = run_episode(sensing, random_actions, seed=3)
    without = run_episode(plain, random_actions, seed=3)
    keep = [i for i, label in enumerate(sensing.observation_labels) if label not in FORCE_LABELS]
    np.testing.assert_array_equal(with_sensor.observations[:, keep], without.observations)
    np.testing.assert_array_equal(with_sensor.contact_force, without.contact_force)
    plain.close()


@pytest.mark.parametrize(
    "policy",
    [fingertip_press(push=LIGHT_PUSH), fingertip_press(), side_press],
    ids=["light", "tip", "side"],
)
def test_it_reads_the_force_the_cap_pushes_back_with(sensing: RobotTaskEnv, policy) -> None:
    episode = run_episode(sensing, policy, seed=0)
    sensed = _sensed_newtons(sensing, episode.observations)
    force = np.asarray(episode.contact_force)
    free = force == 0
    assert free.any() and np.all(sensed[free] == 0.0)  # nothing touches, nothing is felt
    # Only the cap touches the hand in these presses: the sensor reads the same force, upward,
    # up to its range. The vector sum is shorter where the normal turns within a step (a
    # touch-down on the cap's edge), and the same where the press is held.
    within_range = (force > 0) & (force < 100.0)
    assert within_range.sum() >= 30
    magnitude = np.linalg.norm(sensed[within_range], axis=1)
    assert np.all(magnitude <= force[within_range] * (1 + 1e-4))
    held = np.isclose(magnitude, force[within_range], rtol=1e-4)
    assert held.mean() > 0.9
    assert np.all(sensed[within_range, 2] > 0.5 * force[within_range])
    assert np.all(np.abs(sensed) <= 100.0 + 1e-9)


def test_a_light_press_reads_under_ten_newtons_and_a_firm_one_over(
    sensing: RobotTaskEnv,
) -> None:
    def held(policy) -> float:
        episode = run_episode(sensing, policy, seed=1)
        sensed = np.linalg.norm(_sensed_newtons(sensing, episode.observations), axis=1)
        return float(np.median(sensed[np.asarray(episode.is_success, dtype=bool)]))

    assert held(fingertip_press(push=LIGHT_PUSH)) < 10.0 < held(fingertip_press())


def test_a_run_on_it_ranks_the_references_on_its_own_observations(
    sensing: RobotTaskEnv,
) -> None:
    config = TrainConfig(teacher="tip_vertical", robot="panda_wrist_force")
    ranking = make_reference_ranking(config, load_teacher("tip_vertical"))
    assert ranking is not None
    widths = {record.observations.shape[1] for _, record in ranking.episodes}
    assert widths == {sensing.observation_space.shape[0]}


@pytest.mark.slow
def test_a_run_trains_on_the_sensing_robot_and_its_reward_reads_the_force(
    tmp_path: Path, sensing: RobotTaskEnv
) -> None:
    from custom_behaviors.cli import main
    from custom_behaviors.reward_learning.reward_ensemble import load_reward_model
    from tests.test_training import TINY

    run_dir = tmp_path / "run"
    teacher = f"{Path(__file__).parents[1] / 'benchmarks/teachers/gentle_press.py'}:GentlePress"
    args = ["train", "--teacher", teacher, "--robot", "panda_wrist_force"]
    assert main([*args, "--run-dir", str(run_dir), *TINY, "--reference-episodes", "1"]) == 0
    run = RunDirectory.open(run_dir)
    assert run.config().robot == "panda_wrist_force"
    model = load_reward_model(run_dir / "reward_model.pt")
    assert model.obs_dim == sensing.observation_space.shape[0]
    assert "reference_first" in run.metrics("eval")[-1]
