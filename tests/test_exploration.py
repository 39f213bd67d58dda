"""RUNE's exploration bonus: the members' disagreement, its schedule, where it pays, and the
settings and checkpoint that carry it."""

from __future__ import annotations

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.reward_ensemble import RewardEnsemble, load_reward_model
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_records import ScoredSet
from custom_behaviors.reward_learning.synthetic_scores import (
    ACTION_DIM,
    STATE_DIM,
    make_problem,
)
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.exploration import ExplorationSchedule, MemberScales
from custom_behaviors.training.feedback_setup import make_feedback
from custom_behaviors.training.rewards import LearnedReward
from custom_behaviors.training.trainer import make_teacher

pytestmark = pytest.mark.usefixtures("one_torch_thread")
SMALL = RewardModelConfig(hidden_sizes=(64, 64, 64))


def test_members_alike_up_to_offset_and_scale_do_not_disagree() -> None:
    base = np.array([0.1, -0.3, 0.5, 0.2])
    members = np.stack([base, 2.0 * base + 1.0, 0.5 * base - 3.0])
    scales = MemberScales.fit(members)
    np.testing.assert_allclose(scales.disagreement(members), 0.0, atol=1e-12)
    # One member reversed: its standardized rewards are the others' negated, so on each step
    # the three are (z, z, -z) with spread |z| * std(1, 1, -1).
    flipped = np.stack([base, base, -base])
    z = (base - base.mean()) / base.std()
    expected = np.abs(z) * np.std([1.0, 1.0, -1.0])
    np.testing.assert_allclose(MemberScales.fit(flipped).disagreement(flipped), expected)


def test_the_bonus_decays_geometrically_with_env_steps() -> None:
    schedule = ExplorationSchedule(beta0=0.5, decay=1e-4)
    assert schedule.beta(0) == 0.5
    assert schedule.beta(10_000) == pytest.approx(0.5 * (1 - 1e-4) ** 10_000)
    assert schedule.beta(10_000) < schedule.beta(5_000) < schedule.beta(0)
    assert ExplorationSchedule(beta0=0.5, decay=0.0).beta(10**6) == 0.5


def _trained_reward(beta0: float) -> tuple[LearnedReward, ScoredSet]:
    scored = make_problem(num_train=60, num_test=0, seed=0).scored_set()
    ensemble = RewardEnsemble(STATE_DIM, ACTION_DIM, SMALL, size=3)
    reward = LearnedReward(ensemble, "standardize", ExplorationSchedule(beta0, 0.0))
    metrics = reward.update(scored, 150, np.random.default_rng(0))
    assert metrics["exploration_beta"] == beta0 and metrics["exploration_bonus"] > 0
    return reward, scored


def test_the_bonus_pays_more_where_no_scored_episode_went() -> None:
    reward, scored = _trained_reward(beta0=1.0)
    seen = np.concatenate(scored.states)
    # The scored paths run between standard-normal points; these lie far outside them.
    unseen = seen + 6.0 * np.sign(seen)
    actions = np.zeros((len(seen), ACTION_DIM), dtype=np.float32)
    members_seen = reward.model.member_rewards(seen, actions)
    members_unseen = reward.model.member_rewards(unseen, actions)
    spread_seen = reward.member_scales.disagreement(members_seen).mean()
    spread_unseen = reward.member_scales.disagreement(members_unseen).mean()
    assert spread_unseen > 1.5 * spread_seen
    # The agent's reward is the standardized mean plus beta times that spread.
    exploit = (members_unseen.mean(axis=0) - reward.offset) / reward.scale
    np.testing.assert_allclose(
        reward.predict_rewards(unseen, actions),
        exploit + reward.member_scales.disagreement(members_unseen),
        rtol=1e-5,
        atol=1e-5,
    )


def test_the_bonus_goes_with_the_checkpoint(tmp_path) -> None:
    reward, scored = _trained_reward(beta0=0.3)
    reward.env_steps = 2_000
    states = np.concatenate(scored.states)[:50]
    actions = np.zeros((50, ACTION_DIM), dtype=np.float32)
    reward.model.save(tmp_path / "reward_model.pt")
    restored = LearnedReward(
        RewardEnsemble(STATE_DIM, ACTION_DIM, SMALL, size=3),
        "standardize",
        ExplorationSchedule(0.3, 0.0),
    )
    restored.model = load_reward_model(tmp_path / "reward_model.pt")
    restored.load_state_dict(reward.state_dict())
    restored.env_steps = 2_000
    np.testing.assert_array_equal(
        restored.predict_rewards(states, actions), reward.predict_rewards(states, actions)
    )


def test_scores_get_the_bonus_and_an_ensemble_by_default_and_preferences_do_not(
    tmp_path,
) -> None:
    teacher = make_teacher(TrainConfig())
    default, _ = make_feedback(TrainConfig(), teacher, tmp_path / "a.sqlite", STATE_DIM, ACTION_DIM)
    assert isinstance(default.model, RewardEnsemble) and len(default.model.members) == 3
    assert default.exploration == ExplorationSchedule(0.5, 1e-5)
    off = TrainConfig(exploration_bonus=0)
    plain, _ = make_feedback(off, teacher, tmp_path / "b.sqlite", STATE_DIM, ACTION_DIM)
    assert isinstance(plain.model, RewardModel) and plain.exploration is None
    config = TrainConfig(exploration_bonus=0.1, ensemble_size=4)
    explored, _ = make_feedback(config, teacher, tmp_path / "c.sqlite", STATE_DIM, ACTION_DIM)
    assert len(explored.model.members) == 4
    assert explored.exploration == ExplorationSchedule(0.1, 1e-5)
    # PEBBLE's baseline keeps PEBBLE's reward; a reward that is not learned needs no ensemble.
    assert TrainConfig(feedback="preferences").exploration_bonus == 0.0
    assert TrainConfig(reward="true").exploration_bonus == 0.0
    # A run written before the bonus existed resumes without it.
    old = {k: v for k, v in TrainConfig().to_dict().items() if k != "exploration_bonus"}
    assert TrainConfig.from_dict(old).exploration_bonus == 0.0
    with pytest.raises(UserError, match="--ensemble-size 4 is a setting of --feedback prefer"):
        TrainConfig(exploration_bonus=0, ensemble_size=4)
    with pytest.raises(UserError, match="--exploration-bonus -0.1"):
        TrainConfig(exploration_bonus=-0.1)
    with pytest.raises(ValueError, match="needs a reward ensemble"):
        LearnedReward(RewardModel(STATE_DIM, ACTION_DIM), exploration=ExplorationSchedule(1, 0))
