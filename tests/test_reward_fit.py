"""`--reward-fit-accuracy`: a scores run's reward updates that stop once they fit.

The rule itself (a window of steps that orders its pairs, a loss that stopped falling) is
tested on the reward model in tests/test_reward_model.py; here, the setting around it."""

from pathlib import Path

import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.feedback_setup import make_feedback


def test_a_fraction_outside_0_1_is_refused_naming_the_flag() -> None:
    with pytest.raises(UserError, match="--reward-fit-accuracy 1.5: expected a fraction"):
        TrainConfig(reward_fit_accuracy=1.5)


def test_preferences_keep_b_prefs_own_rule() -> None:
    with pytest.raises(UserError, match="--reward-fit-accuracy 0.97.* --feedback scores"):
        TrainConfig(feedback="preferences", reward_fit_accuracy=0.97)


def test_a_run_from_before_the_setting_resumes_taking_every_step() -> None:
    old = TrainConfig().to_dict()
    del old["reward_fit_accuracy"]
    assert TrainConfig.from_dict(old).reward_fit_accuracy == 0.0


def test_every_member_of_the_reward_ensemble_stops_by_the_setting(tmp_path: Path) -> None:
    config = TrainConfig(reward_fit_accuracy=0.97, example_episodes=0)
    teacher = load_teacher(config.teacher)
    learned, _ = make_feedback(config, teacher, tmp_path / "scores.sqlite", 26, 4)
    members = getattr(learned.model, "members", [learned.model])
    assert len(members) == 3 and {m.config.fit_accuracy for m in members} == {0.97}
