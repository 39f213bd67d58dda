"""Per-step rewards the agent can learn on, behind one call signature.

Step t's reward is a function of the state the t-th action reached (and, for a state-action
reward net, that action): the same row the teacher's intent and the scoring buffer use.
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.noisy_teacher import NoisyTeacher
from custom_behaviors.reward_model import RewardModel
from custom_behaviors.teacher import ScriptedTeacher, Teacher


def intent_source(teacher: Teacher) -> ScriptedTeacher | None:
    """The scripted teacher whose per-step intent stands behind `teacher`'s scores, if any
    (a noisy teacher's intent is its wrapped teacher's: noise is on scores, not intent)."""
    if isinstance(teacher, NoisyTeacher):
        teacher = teacher.teacher
    return teacher if isinstance(teacher, ScriptedTeacher) else None


class StepReward(Protocol):
    def __call__(self, next_observation: np.ndarray, action: np.ndarray, info: Mapping[str, Any], env_reward: float) -> float: ...


class LearnedReward:
    """r_theta on the reached state; 0 until the reward model has had a first update."""

    def __init__(self, model: RewardModel) -> None:
        self.model = model
        self.trained = False

    def __call__(self, next_observation: np.ndarray, action: np.ndarray, info: Mapping[str, Any], env_reward: float) -> float:
        if not self.trained:
            return 0.0
        actions = action[None] if self.model.config.input == "state_action" else None
        return float(self.model.predict_rewards(next_observation[None], actions)[0])


class TrueReward:
    """The teacher's own per-step intent: the paper's 'SAC with true reward' yardstick."""

    def __init__(self, teacher: Teacher) -> None:
        scripted = intent_source(teacher)
        if scripted is None:
            raise UserError(
                f"--reward true needs a scripted teacher with a per-step intent; {teacher.name!r} has none"
            )
        self.teacher = scripted

    def __call__(self, next_observation: np.ndarray, action: np.ndarray, info: Mapping[str, Any], env_reward: float) -> float:
        step = EpisodeRecord.from_steps([next_observation], [action], [info])
        return float(self.teacher.intent(step)[0])


class SparseReward:
    """The env's own reward: 1 while the button is pressed, else 0."""

    def __call__(self, next_observation: np.ndarray, action: np.ndarray, info: Mapping[str, Any], env_reward: float) -> float:
        return float(env_reward)
