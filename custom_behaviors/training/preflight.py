"""Checks of a new run's plugins, before its run directory is made.

A refused command leaves nothing behind: an unknown teacher, task or robot, or a `--reward true`
for a teacher with no per-step intent, is found here, not after config.json was written.
"""

from __future__ import annotations

from custom_behaviors import registry
from custom_behaviors.errors import UserError
from custom_behaviors.preferences import check_preference_teacher
from custom_behaviors.teacher import load_teacher
from custom_behaviors.teacher_models import make_imperfect
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.example_episodes import check_example_settings
from custom_behaviors.training.rewards import TrueReward


def check_plugins(config: TrainConfig) -> None:
    """Load the run's teacher (built: its constructor may refuse), task and robot classes; raise
    UserError naming the bad one."""
    teacher = load_teacher(config.teacher)
    registry.load("tasks", config.task)
    registry.load("robots", config.robot)
    if teacher.interactive and config.teacher_noise:
        raise UserError(
            f"--teacher-noise imitates a person's imperfections; {config.teacher!r} is a person "
            "already: drop --teacher-noise"
        )
    check_example_settings(config)
    if config.reward == "true":
        TrueReward(teacher)  # refuses a teacher with no per-step intent
    if config.feedback == "preferences":
        if teacher.interactive:
            raise UserError(
                f"--feedback preferences: teacher {config.teacher!r} is a person at the scoring "
                "page, which asks for scores only; use --feedback scores"
            )
        check_preference_teacher(make_imperfect(teacher, config.teacher_noise, config.seed))
