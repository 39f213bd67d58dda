"""How the learned reward ranks check-teacher's reference episodes, at every evaluation.

`reward_fidelity` ranks the policy's own recent episodes. Once the policy has settled near one
behaviour that says little about where the reward puts the teacher's style: PEBBLE's reward for
tip_vertical read 0.91 there while it ranked a hover above the style's own press
(benchmarks/README.md, scores against preferences). The reference episodes are fixed (random
actions, both styles' presses, a tilt sweep, slow, light and hard presses, late and brief
presses, a hover), so these figures compare across a run and across runs:

- `reference_fidelity`: Kendall tau between r_theta's returns of the reference episodes and the
  noiseless scripted teacher's scores of them;
- `reference_first`: the group whose mean learned return is highest, and
  `reference_first_score` the teacher's mean score of that group (10 when the reward puts a
  full-marks behaviour on top).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import (
    REFERENCE_GROUPS,
    REFERENCE_ROBOTS,
    REFERENCE_TASK,
    reference_episodes,
)
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.training.config import TrainConfig

# The scripted reference policies drive the Panda on REFERENCE_TASK (as check-teacher does); the
# episodes are run on the run's own robot, so r_theta reads the observations it was trained on.
REFERENCE_SEED = 0  # one set for every run, whatever its seed: figures compare across seeds


class ReturnModel(Protocol):
    def predict_rewards(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray: ...


class ReferenceRanking:
    """The reference episodes, run once in an env of their own (the training and evaluation
    envs' generators are not touched), and the judge's scores of them."""

    def __init__(self, judge: ScriptedTeacher, episodes: int, robot: str = "panda") -> None:
        env = RobotTaskEnv(robot=robot, task=REFERENCE_TASK)
        try:
            self.episodes = list(
                reference_episodes(env, REFERENCE_GROUPS, episodes, REFERENCE_SEED)
            )
        finally:
            env.close()
        self.groups = [group.name for group, _ in self.episodes]
        self.scores = np.array([judge.score(record) for _, record in self.episodes])

    def returns(self, model: ReturnModel) -> np.ndarray:
        """r_theta's return of each reference episode, in `episodes` order."""
        return np.array(
            [
                float(model.predict_rewards(record.observations, record.actions).sum())
                for _, record in self.episodes
            ]
        )

    def group_means(self, values: np.ndarray) -> dict[str, float]:
        """The mean of per-episode `values` (returns, scores) over each group, in set order."""
        groups = np.array(self.groups)
        return {name: float(values[groups == name].mean()) for name in dict.fromkeys(self.groups)}

    def __call__(self, model: ReturnModel) -> dict[str, Any]:
        returns = self.returns(model)
        means = self.group_means(returns)
        first = max(means, key=means.__getitem__)
        return {
            "reference_fidelity": kendall_tau_b(returns, self.scores),
            "reference_first": first,
            "reference_first_score": round(self.group_means(self.scores)[first], 2),
        }


def make_reference_ranking(
    config: TrainConfig, judge: ScriptedTeacher | None
) -> ReferenceRanking | None:
    """The ranking a run logs, or None: asked for no episodes, no learned reward, no scripted
    judge (a person), or a robot or task the reference policies do not drive."""
    if (
        config.reference_episodes == 0
        or config.reward != "learned"
        or judge is None
        or config.robot not in REFERENCE_ROBOTS
        or config.task != REFERENCE_TASK
    ):
        return None
    return ReferenceRanking(judge, config.reference_episodes, config.robot)
