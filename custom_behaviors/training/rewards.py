"""Per-step rewards the agent can learn on, behind one call signature.

Step t's reward is a function of the state the t-th action reached (and, for a state-action
reward net, that action): the same row the teacher's intent and the scoring buffer use.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.preference_buffer import PreferenceSet
from custom_behaviors.reward_learning.reward_ensemble import RewardEnsemble
from custom_behaviors.reward_learning.reward_model import RewardModel
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet
from custom_behaviors.teacher import ScriptedTeacher, Teacher
from custom_behaviors.teacher_models import without_noise
from custom_behaviors.training.exploration import ExplorationSchedule, MemberScales


def intent_source(teacher: Teacher) -> ScriptedTeacher | None:
    """The scripted teacher whose per-step intent stands behind `teacher`'s scores, if any
    (a noisy teacher's intent is its wrapped teacher's: noise is on scores, not intent)."""
    teacher = without_noise(teacher)
    return teacher if isinstance(teacher, ScriptedTeacher) else None


class StepReward(Protocol):
    def __call__(
        self,
        next_observation: np.ndarray,
        action: np.ndarray,
        info: Mapping[str, Any],
        env_reward: float,
    ) -> float: ...


REWARD_SCALINGS = ("none", "standardize")


class LearnedReward:
    """r_theta on the reached state, as the agent gets it; 0 until the model's first update.

    With scaling "standardize" the agent gets (r_theta - mean) / std, the statistics taken
    over every step of the scored trajectories at each reward update (`update`).
    Smoothed labels shrink r_theta's spread several times over (their targets cap how far
    apart two returns may be), and SAC's entropy bonus weighs against the reward's scale, so
    without it the label mode would also change how greedy the agent is.

    With an `exploration` schedule (an ensemble model only) the agent also gets RUNE's bonus,
    beta_t times the members' disagreement (`training.exploration`), beta_t at `env_steps`,
    which the training loop keeps current.
    """

    def __init__(
        self,
        model: RewardModel | RewardEnsemble,
        scaling: str = "standardize",
        exploration: ExplorationSchedule | None = None,
    ) -> None:
        if scaling not in REWARD_SCALINGS:
            raise UserError(f"reward scaling {scaling!r} is not one of {REWARD_SCALINGS}")
        if exploration is not None and not isinstance(model, RewardEnsemble):
            raise ValueError("an exploration bonus needs a reward ensemble to disagree")
        self.model = model
        self.scaling = scaling
        self.exploration = exploration
        self.env_steps = 0
        self.trained = False
        self.offset, self.scale = 0.0, 1.0
        self.member_scales: MemberScales | None = None

    def update(
        self, scored: ScoredSet | PreferenceSet, steps: int, rng: np.random.Generator
    ) -> dict[str, float]:
        """Train r_theta on the scored set (an ensemble: on the answered preference queries),
        then refit the agent's scaling to its steps; the reward is live (non-zero) from here
        on. Returns the model's and the scaling's metrics."""
        metrics = {
            f"reward_{key}": value for key, value in self.model.update(scored, steps, rng).items()
        }
        self.trained = True
        metrics.update(self._refit_scaling(scored.states, scored.actions))
        return metrics

    def _refit_scaling(
        self, states: Sequence[np.ndarray], actions: Sequence[np.ndarray]
    ) -> dict[str, float]:
        states_flat, actions_flat = np.concatenate(states), np.concatenate(actions)
        metrics: dict[str, float] = {}
        if self.exploration is None:
            rewards = self.model.predict_rewards(states_flat, actions_flat).astype(np.float64)
        else:
            members = self.model.member_rewards(states_flat, actions_flat)
            rewards = members.mean(axis=0, dtype=np.float64)  # each net is run once
            self.member_scales = MemberScales.fit(members)
            beta = self.exploration.beta(self.env_steps)
            bonus = beta * self.member_scales.disagreement(members)
            # What the bonus is worth on the scored steps, in the agent's reward units.
            metrics.update(exploration_beta=beta, exploration_bonus=float(bonus.mean()))
        if self.scaling == "none":
            return metrics
        # A floor on the std: a model that rates every step alike must not be blown up to noise.
        self.offset, self.scale = float(rewards.mean()), max(float(rewards.std()), 1e-3)
        return {**metrics, "reward_offset": self.offset, "reward_scale": self.scale}

    def predict_rewards(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """The agent's reward for N transitions, (N,) float32.

        A state-only model ignores the actions.
        """
        if self.exploration is None or self.member_scales is None:
            raw = self.model.predict_rewards(states, actions)
            return ((raw - self.offset) / self.scale).astype(np.float32)
        members = self.model.member_rewards(states, actions)
        exploit = (members.mean(axis=0) - self.offset) / self.scale
        bonus = self.exploration.beta(self.env_steps) * self.member_scales.disagreement(members)
        return (exploit + bonus).astype(np.float32)

    def state_dict(self) -> dict[str, Any]:
        """The scaling and whether the reward is live; the weights are saved by the model itself."""
        state: dict[str, Any] = {
            "trained": self.trained,
            "offset": self.offset,
            "scale": self.scale,
        }
        if self.member_scales is not None:
            state["member_scales"] = self.member_scales.to_lists()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.trained = bool(state["trained"])
        self.offset, self.scale = float(state["offset"]), float(state["scale"])
        if "member_scales" in state:
            self.member_scales = MemberScales.from_lists(state["member_scales"])

    def __call__(
        self,
        next_observation: np.ndarray,
        action: np.ndarray,
        info: Mapping[str, Any],
        env_reward: float,
    ) -> float:
        if not self.trained:
            return 0.0
        return float(self.predict_rewards(next_observation[None], action[None])[0])


class TrueReward:
    """The teacher's own per-step intent: the paper's 'SAC with true reward' yardstick."""

    def __init__(self, teacher: Teacher) -> None:
        scripted = intent_source(teacher)
        if scripted is None:
            raise UserError(
                f"--reward true needs a scripted teacher with a per-step intent; "
                f"{teacher.name!r} has none"
            )
        self.teacher = scripted

    def __call__(
        self,
        next_observation: np.ndarray,
        action: np.ndarray,
        info: Mapping[str, Any],
        env_reward: float,
    ) -> float:
        step = EpisodeRecord.from_steps([next_observation], [action], [info])
        return float(self.teacher.intent(step)[0])


class SparseReward:
    """The env's own reward: 1 while the button is pressed, else 0."""

    def __call__(
        self,
        next_observation: np.ndarray,
        action: np.ndarray,
        info: Mapping[str, Any],
        env_reward: float,
    ) -> float:
        return float(env_reward)
