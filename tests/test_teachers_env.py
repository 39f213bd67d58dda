"""The built-in teachers on real episodes of the env: each prefers its own style."""

from __future__ import annotations

import pytest

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import random_actions, run_episode, side_press, tip_press
from custom_behaviors.teacher import load_teacher

TIP, SIDE = load_teacher("tip_vertical"), load_teacher("side_press")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tip_press_pleases_tip_vertical_only(env: RobotTaskEnv, seed: int) -> None:
    episode = run_episode(env, tip_press, seed)
    assert TIP.score(episode) >= 8 and SIDE.score(episode) <= 3
    assert TIP.satisfied(episode) and not SIDE.satisfied(episode)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_side_press_pleases_side_press_only(env: RobotTaskEnv, seed: int) -> None:
    episode = run_episode(env, side_press, seed)
    assert SIDE.score(episode) >= 8 and TIP.score(episode) <= 3
    assert SIDE.satisfied(episode) and not TIP.satisfied(episode)


def test_random_episodes_score_low_under_both(env: RobotTaskEnv) -> None:
    for seed in range(8):
        episode = run_episode(env, random_actions, seed)
        assert TIP.score(episode) < 2.5 and SIDE.score(episode) < 2.5
        assert not TIP.satisfied(episode) and not SIDE.satisfied(episode)
