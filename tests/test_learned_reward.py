"""The learned reward as the agent gets it.

That is r_theta, or r_theta standardized over the scored steps.
"""

from __future__ import annotations

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet
from custom_behaviors.training.rewards import LearnedReward

OBS_DIM, ACT_DIM = 6, 2


def _trajectories(seed: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    states = [
        rng.normal(size=(int(rng.integers(20, 40)), OBS_DIM)).astype(np.float32) for _ in range(5)
    ]
    return states, [np.ones((len(s), ACT_DIM), dtype=np.float32) for s in states]


def _scored(states: list[np.ndarray], actions: list[np.ndarray]) -> ScoredSet:
    n = len(states)
    return ScoredSet(np.arange(1, n + 1), states, actions, np.linspace(0.0, 10.0, n), ["t"] * n)


def _refit(
    reward: LearnedReward, states: list[np.ndarray], actions: list[np.ndarray]
) -> dict[str, float]:
    """An update of no gradient steps: only the input normalisation and the scaling are refitted."""
    metrics = reward.update(_scored(states, actions), 0, np.random.default_rng(0))
    return {
        key: value for key, value in metrics.items() if key in ("reward_offset", "reward_scale")
    }


def test_standardized_reward_has_zero_mean_and_unit_std_over_the_scored_steps() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig(hidden_sizes=(16,)))
    reward = LearnedReward(model, scaling="standardize")
    states, actions = _trajectories(0)
    stats = _refit(reward, states, actions)
    assert reward.trained
    raw = model.predict_rewards(np.concatenate(states))
    assert stats == {
        "reward_offset": pytest.approx(raw.mean(), abs=1e-6),
        "reward_scale": pytest.approx(raw.std(), rel=1e-5),
    }
    scaled = reward.predict_rewards(np.concatenate(states), np.concatenate(actions))
    assert scaled.mean() == pytest.approx(0.0, abs=1e-5) and scaled.std() == pytest.approx(
        1.0, rel=1e-4
    )
    one = reward(states[0][3], actions[0][3], {}, 0.0)  # the env wrapper's path: the same value
    assert one == pytest.approx(float(scaled[3]), rel=1e-5, abs=1e-6)


def test_unscaled_reward_is_r_theta_and_a_flat_model_is_not_blown_up() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig(hidden_sizes=(16,)))
    states, actions = _trajectories(1)
    plain = LearnedReward(model, scaling="none")
    assert _refit(plain, states, actions) == {}
    np.testing.assert_array_equal(
        plain.predict_rewards(states[0], actions[0]), model.predict_rewards(states[0])
    )
    flat = [np.zeros_like(s) for s in states]  # every step the same input: std 0
    scaled = LearnedReward(model, scaling="standardize")
    assert _refit(scaled, flat, actions)["reward_scale"] == 1e-3
    with pytest.raises(UserError, match="reward scaling 'minmax'"):
        LearnedReward(model, scaling="minmax")


def test_state_dict_round_trip_keeps_scaling_and_liveness() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig(hidden_sizes=(16,)))
    reward = LearnedReward(model)
    states, actions = _trajectories(2)
    _refit(reward, states, actions)
    restored = LearnedReward(model)
    assert restored(states[0][0], actions[0][0], {}, 0.0) == 0.0  # not live before its first update
    restored.load_state_dict(reward.state_dict())
    assert restored.state_dict() == reward.state_dict() and restored.trained
    assert restored(states[0][0], actions[0][0], {}, 0.0) == reward(
        states[0][0], actions[0][0], {}, 0.0
    )
