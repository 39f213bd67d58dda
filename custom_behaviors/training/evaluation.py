"""Evaluation: run the policy without exploration and read the metrics of DESIGN.md.

success: the button was pressed; style success: the teacher's `satisfied`; teacher score:
the teacher's mean score of the evaluation episodes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import Teacher, ask_score

EVAL_SEED_BASE = 1_000_000  # evaluation layouts never coincide with training resets

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class TeacherMetrics:
    teacher: str
    success: float  # fraction of episodes pressed
    style_success: float  # fraction the teacher is satisfied with
    teacher_score: float  # mean score, 0-10 (NaN if the teacher skipped every episode)


def run_policy(
    env: RobotTaskEnv, policy: Policy, episodes: int, seed_base: int = EVAL_SEED_BASE
) -> list[EpisodeRecord]:
    """`episodes` full episodes on fixed layouts (seed_base + i), the same for every policy."""
    records = []
    for index in range(episodes):
        observation, _ = env.reset(seed=seed_base + index)
        observations, actions, infos = [], [], []
        truncated = terminated = False
        while not (truncated or terminated):
            action = np.asarray(policy(observation), dtype=np.float32)
            observation, _, terminated, truncated, info = env.step(action)
            observations.append(observation)
            actions.append(action)
            infos.append(info)
        records.append(EpisodeRecord.from_steps(observations, actions, infos))
    return records


def judge(episodes: Sequence[EpisodeRecord], teacher: Teacher) -> TeacherMetrics:
    scores = [
        ask_score(teacher, episode, f"evaluation episode {i}") for i, episode in enumerate(episodes)
    ]
    given = [score for score in scores if score is not None]
    return TeacherMetrics(
        teacher=teacher.name,
        success=float(np.mean([episode.success for episode in episodes])),
        style_success=float(np.mean([teacher.satisfied(episode) for episode in episodes])),
        teacher_score=float(np.mean(given)) if given else float("nan"),
    )
