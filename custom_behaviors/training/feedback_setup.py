"""The reward and the loop a run's kind of feedback needs, built from its config.

Scores: one r_theta (`RewardModel`) and the paper's `FeedbackLoop` on the scoring buffer; an
ensemble of them with the exploration bonus, which needs members to disagree.
Preferences: PEBBLE's ensemble (`RewardEnsemble`) and the `PreferenceLoop` on preference
queries kept in the same SQLite file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from custom_behaviors.reward_learning.preference_buffer import PreferenceBuffer
from custom_behaviors.reward_learning.reward_ensemble import RewardEnsemble
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import Teacher
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.exploration import ExplorationSchedule
from custom_behaviors.training.feedback_loop import FeedbackLoop
from custom_behaviors.training.preference_loop import PreferenceLoop
from custom_behaviors.training.rewards import LearnedReward


def make_feedback(
    config: TrainConfig, teacher: Teacher, scores_path: Path, obs_dim: int, act_dim: int
) -> tuple[LearnedReward, FeedbackLoop | PreferenceLoop]:
    """The learned reward the agent gets, and the loop that asks the teacher and trains it."""
    rng = np.random.default_rng(config.seed)
    exploration = (
        ExplorationSchedule(config.exploration_bonus, config.exploration_decay)
        if config.exploration_bonus > 0
        else None
    )
    if config.feedback == "preferences":
        model_config = RewardModelConfig(
            input=config.reward_input, precision=config.reward_precision, seed=config.seed
        )
        ensemble = RewardEnsemble(obs_dim, act_dim, model_config, size=config.ensemble_size)
        learned = LearnedReward(ensemble, config.reward_scaling, exploration)
        return learned, PreferenceLoop(config, teacher, PreferenceBuffer(scores_path), learned, rng)
    model_config = RewardModelConfig(
        input=config.reward_input,
        label_mode=config.label_mode,
        pair_sampling=config.pair_sampling,
        precision=config.reward_precision,
        fit_accuracy=config.reward_fit_accuracy,
        seed=config.seed,
    )
    model: RewardModel | RewardEnsemble = (
        RewardModel(obs_dim, act_dim, model_config)
        if exploration is None
        else RewardEnsemble(obs_dim, act_dim, model_config, size=config.ensemble_size)
    )
    learned = LearnedReward(model, config.reward_scaling, exploration)
    return learned, FeedbackLoop(config, teacher, ScoringBuffer(scores_path), learned, rng)
