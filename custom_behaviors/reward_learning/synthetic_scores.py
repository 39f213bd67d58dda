"""A scoring problem with a known per-step reward, to check reward learning without a robot.

States in R^8 move along noisy straight paths of 50-100 steps; the true per-step reward is
tanh(w . s); a trajectory's score is its true return mapped linearly onto 0-10 over the whole
set. A reward model trained on the scores of the first `num_train` trajectories is judged by
`fidelity`: Kendall tau between its returns and the true returns of the held-out ones. The
tests and `benchmarks/label_noise.py` use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet
from custom_behaviors.teacher import SCORE_MAX, SCORE_MIN
from custom_behaviors.teacher_models import SCORE_STEP

STATE_DIM = 8
ACTION_DIM = 2  # the trajectories carry zero actions, so state_action models run too


@dataclass(frozen=True)
class SyntheticProblem:
    train: list[np.ndarray]  # states (T_n, STATE_DIM) of the scored trajectories
    test: list[np.ndarray]  # states of the held-out trajectories
    train_returns: np.ndarray
    test_returns: np.ndarray
    scores: np.ndarray  # of `train`, 0-10

    def scored_set(self, scores: np.ndarray | None = None) -> ScoredSet:
        """The training trajectories with `scores` (default: the true ones)."""
        scores = self.scores if scores is None else np.asarray(scores, dtype=np.float64)
        actions = [np.zeros((len(states), ACTION_DIM), dtype=np.float32) for states in self.train]
        count = len(self.train)
        return ScoredSet(np.arange(count), self.train, actions, scores, ["synthetic"] * count)

    def noisy_scores(self, variance: float, seed: int) -> np.ndarray:
        """The scores as a noisy teacher gives them: N(s, variance), to half points, clipped."""
        rng = np.random.default_rng(seed)
        noisy = self.scores + rng.normal(scale=np.sqrt(variance), size=len(self.scores))
        return np.clip(SCORE_STEP * np.round(noisy / SCORE_STEP), SCORE_MIN, SCORE_MAX)

    def fidelity(self, model: RewardModel) -> float:
        """Kendall tau between the model's and the true returns of the held-out trajectories."""
        return kendall_tau_b(model.predict_returns(self.test), self.test_returns)


def make_problem(num_train: int = 100, num_test: int = 200, seed: int = 0) -> SyntheticProblem:
    """The problem described above; the same seed gives the same trajectories and scores."""
    rng = np.random.default_rng(seed)
    weights = rng.normal(size=STATE_DIM) / np.sqrt(STATE_DIM)
    trajectories = []
    for _ in range(num_train + num_test):
        steps = int(rng.integers(50, 101))
        start, end = rng.normal(size=STATE_DIM), rng.normal(size=STATE_DIM)
        along = np.linspace(0.0, 1.0, steps)[:, None]
        path = start + along * (end - start) + rng.normal(scale=0.1, size=(steps, STATE_DIM))
        trajectories.append(path.astype(np.float32))
    returns = np.array([np.tanh(states @ weights).sum() for states in trajectories])
    scores = 10 * (returns - returns.min()) / (returns.max() - returns.min())
    return SyntheticProblem(
        trajectories[:num_train],
        trajectories[num_train:],
        returns[:num_train],
        returns[num_train:],
        scores[:num_train],
    )


def train_and_judge(
    problem: SyntheticProblem,
    scores: np.ndarray,
    config: RewardModelConfig,
    steps: int,
    update_seed: int = 1,
) -> tuple[float, dict[str, float]]:
    """Train a fresh model on `scores` for `steps` gradient steps; its fidelity and update stats."""
    model = RewardModel(STATE_DIM, ACTION_DIM, config)
    stats = model.update(problem.scored_set(scores), steps, np.random.default_rng(update_seed))
    return problem.fidelity(model), stats
