"""The learned reward as the agent gets it: r_theta, or r_theta standardized over the scored steps."""

from __future__ import annotations

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.training.rewards import LearnedReward

OBS_DIM, ACT_DIM = 6, 2


def _trajectories(seed: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    states = [rng.normal(size=(int(rng.integers(20, 40)), OBS_DIM)).astype(np.float32) for _ in range(5)]
    return states, [np.ones((len(s), ACT_DIM), dtype=np.float32) for s in states]


def test_standardized_reward_has_zero_mean_and_unit_std_over_the_scored_steps() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig(hidden_sizes=(16,)))
    reward = LearnedReward(model, scaling="standardize")
    states, actions = _trajectories(0)
    stats = reward.refit_scaling(states, actions)
    raw = model.predict_rewards(np.concatenate(states))
    assert stats == {"reward_offset": pytest.approx(raw.mean(), abs=1e-6), "reward_scale": pytest.approx(raw.std(), rel=1e-5)}
    scaled = reward.predict_rewards(np.concatenate(states), np.concatenate(actions))
    assert scaled.mean() == pytest.approx(0.0, abs=1e-5) and scaled.std() == pytest.approx(1.0, rel=1e-4)
    reward.trained = True
    one = reward(states[0][3], actions[0][3], {}, 0.0)  # the env wrapper's path: the same value
    assert one == pytest.approx(float(scaled[3]), rel=1e-5, abs=1e-6)


def test_unscaled_reward_is_r_theta_and_a_flat_model_is_not_blown_up() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig(hidden_sizes=(16,)))
    states, actions = _trajectories(1)
    plain = LearnedReward(model, scaling="none")
    assert plain.refit_scaling(states, actions) == {}
    np.testing.assert_array_equal(plain.predict_rewards(states[0], actions[0]), model.predict_rewards(states[0]))
    flat = [np.zeros_like(s) for s in states]  # every step the same input: std 0
    scaled = LearnedReward(model, scaling="standardize")
    assert scaled.refit_scaling(flat, actions)["reward_scale"] == 1e-3
    with pytest.raises(UserError, match="reward scaling 'minmax'"):
        LearnedReward(model, scaling="minmax")
