"""PEBBLE's reward ensemble: Bradley-Terry on segment pairs, disagreement, query choice."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.reward_learning.preference_buffer import PreferenceSet
from custom_behaviors.reward_learning.reward_ensemble import RewardEnsemble, load_reward_model
from custom_behaviors.reward_learning.reward_model import RewardModelConfig
from custom_behaviors.reward_learning.segment_queries import choose_queries, sample_segment_pairs

SMALL = RewardModelConfig(hidden_sizes=(32, 32), batch_size=32, seed=3)


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _queries(rng: np.random.Generator, n: int, length: int = 5) -> PreferenceSet:
    """Segments of 2-D states whose true reward is the first coordinate; b preferred when its
    sum is larger (0.5 when they are within 0.05)."""
    states_a, states_b = rng.normal(size=(2, n, length, 2)).astype(np.float32)
    actions = np.zeros((n, length, 1), np.float32)
    diff = states_b[..., 0].sum(1) - states_a[..., 0].sum(1)
    labels = np.where(np.abs(diff) < 0.05, 0.5, (diff > 0).astype(float))
    return PreferenceSet(np.arange(n), states_a, actions, states_b, actions, labels)


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
def test_the_ensemble_learns_the_preferences_and_its_mean_is_the_reward(precision: str) -> None:
    rng = np.random.default_rng(0)
    ensemble = RewardEnsemble(2, 1, replace(SMALL, precision=precision), size=3)
    weights = [m.net.body[0].weight.detach().clone() for m in ensemble.members]
    assert not any(bool((weights[0] == w).all()) for w in weights[1:])  # three different nets
    train, held_out = _queries(rng, 200), _queries(rng, 100)
    metrics = ensemble.update(train, 60, rng)
    assert metrics["num_trajectories"] == 200 and np.isfinite(metrics["loss"])
    # B-Pref's stop: epochs until the members fit the answers (a few easy ones), not all 60
    few = RewardEnsemble(2, 1, SMALL, size=3).update(_queries(rng, 10), 60, rng)
    assert few["accuracy"] > 0.97 and few["epochs"] < 60
    p = ensemble.preference_probabilities(
        held_out.states_a, held_out.actions_a, held_out.states_b, held_out.actions_b
    )
    assert p.shape == (3, 100)
    decided = held_out.labels != 0.5
    agree = (p.mean(0) > 0.5) == (held_out.labels > 0.5)
    assert agree[decided].mean() > 0.85
    states = rng.normal(size=(7, 2)).astype(np.float32)
    members = np.stack([m.predict_rewards(states) for m in ensemble.members])
    np.testing.assert_allclose(ensemble.predict_rewards(states), members.mean(0), rtol=1e-6)


def test_disagreement_is_the_members_spread_and_survives_a_save(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    ensemble = RewardEnsemble(2, 1, SMALL, size=3)
    ensemble.update(_queries(rng, 50), 5, rng)
    q = _queries(rng, 20)
    sides = (q.states_a, q.actions_a, q.states_b, q.actions_b)
    spread = ensemble.disagreement(*sides)
    np.testing.assert_allclose(spread, ensemble.preference_probabilities(*sides).std(0))
    assert spread.min() >= 0 and spread.max() > 0
    ensemble.save(tmp_path / "reward_model.pt")
    loaded = load_reward_model(tmp_path / "reward_model.pt")
    assert isinstance(loaded, RewardEnsemble) and len(loaded.members) == 3
    np.testing.assert_array_equal(loaded.disagreement(*sides), spread)


def test_disagreement_asks_about_the_pairs_the_members_disagree_on_most() -> None:
    lengths = [100, 100, 30]
    rows = sample_segment_pairs(lengths, 500, 50, np.random.default_rng(2))
    assert set(rows[:, 0]) | set(rows[:, 2]) <= {0, 1}  # the 30-step episode holds no segment
    assert rows[:, [1, 3]].min() >= 0 and rows[:, [1, 3]].max() <= 50
    seen: list[np.ndarray] = []

    def spread(candidates: np.ndarray) -> np.ndarray:
        seen.append(candidates)
        return candidates[:, 1] + 100.0 * candidates[:, 3]  # known: largest start b first

    picked = choose_queries(lengths, 4, 50, np.random.default_rng(3), "disagreement", spread)
    candidates = seen[0]
    assert len(candidates) == 40  # B-Pref's large_batch: 10 candidates per query asked
    best = np.argsort(-spread(candidates), kind="stable")[:4]
    np.testing.assert_array_equal(picked, candidates[best])
    uniform = choose_queries(lengths, 4, 50, np.random.default_rng(3), "uniform", spread)
    assert len(seen) == 2 and len(uniform) == 4  # uniform never asks the ensemble
