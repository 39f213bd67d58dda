"""Scripted example episodes that the teacher scores before training (`--example-episodes N`).

Not in the paper. Its reward model learns only from the policy's own episodes, and a style
that no early policy shows is missing from them: gentle_press's policies tapped the cap, and
r_theta rated a steady light hold, which none of them showed, below the taps it had seen
(benchmarks/README.md, "A force the robot can feel"). The examples are check-teacher's
reference groups (every built-in style's press, a tilt sweep, slow, light and hard presses,
a light side press, late and brief presses, a hover, random actions), N episodes each, scored
once as the run starts and counted in the feedback budget. A light press in two poses matters:
with the vertical one alone, r_theta put gentle_press's force preference on the pose, and paid
a light flat-hand press like a hard one (benchmarks/README.md, "The force preference put on
the pose"). They are seeded apart from the reference ranking's episodes, so that the ranking
still judges the reward on button places it was not taught.
"""

from __future__ import annotations

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.reference_episodes import (
    REFERENCE_GROUPS,
    REFERENCE_ROBOTS,
    REFERENCE_TASK,
    run_episode,
)
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.reference_ranking import REFERENCE_SEED

EXAMPLE_SEED = REFERENCE_SEED + 1_000  # the ranking's episodes are seeded 0, 1, ...


def check_example_settings(config: TrainConfig) -> None:
    """Refuse examples that cannot be run or scored; raises UserError naming the flag."""
    if config.example_episodes == 0:
        return
    flag = f"--example-episodes {config.example_episodes}"
    if config.robot not in REFERENCE_ROBOTS or config.task != REFERENCE_TASK:
        raise UserError(
            f"{flag}: the scripted examples drive the robots {', '.join(REFERENCE_ROBOTS)} on "
            f"the task {REFERENCE_TASK}; this run is --robot {config.robot} --task {config.task}"
        )
    needed = config.example_episodes * len(REFERENCE_GROUPS)
    if needed > config.max_feedback:
        raise UserError(
            f"{flag} asks for {needed} scores before training ({len(REFERENCE_GROUPS)} groups), "
            f"more than the budget --max-feedback {config.max_feedback}"
        )


def example_episodes(robot: str, per_group: int) -> list[tuple[str, EpisodeRecord]]:
    """`per_group` episodes of each reference group as (group name, record), group by group,
    run in an env of their own: the training env's generators are not touched."""
    env = RobotTaskEnv(robot=robot, task=REFERENCE_TASK)
    try:
        return [
            (group.name, run_episode(env, group.policy, EXAMPLE_SEED + index))
            for group in REFERENCE_GROUPS
            for index in range(per_group)
        ]
    finally:
        env.close()
