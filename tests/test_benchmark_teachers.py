"""The benchmark teachers in benchmarks/teachers/: loaded by path spec as a user's plugin would be,
each ranks its own scripted press above random actions and above a press off its style, and its
`satisfied` tells the two apart. Real physics, one short episode per case."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reference_episodes import (
    HARD_PUSH,
    LIGHT_PUSH,
    Policy,
    fingertip_press,
    random_actions,
    run_episode,
    tip_press,
)
from custom_behaviors.teacher import ScriptedTeacher, Teacher, load_teacher

TEACHERS = Path(__file__).resolve().parents[1] / "benchmarks" / "teachers"
SEEDS = (0, 1)  # two button places per case: enough to catch a press that passes by chance


def _diagonal_press() -> Policy:
    """The scripted press off vertical_drop's path, loaded from its file beside the teachers."""
    path = TEACHERS / "diagonal_press.py"
    spec = importlib.util.spec_from_file_location("benchmark_diagonal_press", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.diagonal_press


# spec (file:Class), its own style's scripted press, presses off its style.
CASES: dict[str, tuple[str, Callable[[], Policy], dict[str, Callable[[], Policy]]]] = {
    "tilted_tip_60": (
        "tilted_tip_60.py:TiltedTip60",
        lambda: fingertip_press(60.0),
        {
            "vertical tips": lambda: tip_press,
            "tilt 45": lambda: fingertip_press(45.0),
            "tilt 75": lambda: fingertip_press(75.0),
        },
    ),
    "tilted_tip_30": (
        "tilted_tip_30.py:TiltedTip30",
        lambda: fingertip_press(30.0),
        {
            "vertical tips": lambda: tip_press,  # tip_vertical's own press
            "tilt 15": lambda: fingertip_press(15.0),  # satisfies tip_vertical, not this
            "tilt 45": lambda: fingertip_press(45.0),
        },
    ),
    "gentle_press": (
        "gentle_press.py:GentlePress",
        lambda: fingertip_press(push=LIGHT_PUSH),
        {
            "into the stop": lambda: tip_press,
            "hard": lambda: fingertip_press(push=HARD_PUSH),
        },
    ),
    "vertical_drop": (
        "vertical_drop.py:VerticalDrop",
        lambda: tip_press,
        {"straight from the start": _diagonal_press},
    ),
}


def _load(name: str) -> Teacher:
    return load_teacher(f"{TEACHERS / CASES[name][0]}")


_RUN: dict[str, list[EpisodeRecord]] = {}  # episodes by label: each runs once per session


def _episodes(env: RobotTaskEnv, label: str, policy: Callable[[], Policy]) -> list[EpisodeRecord]:
    """The SEEDS episodes of a policy, run on first use (the tests share them)."""
    if label not in _RUN:
        _RUN[label] = [run_episode(env, policy(), seed) for seed in SEEDS]
    return _RUN[label]


@pytest.mark.parametrize("name", CASES)
def test_loads_by_path_spec_with_its_own_name(name: str) -> None:
    teacher = _load(name)
    assert teacher.name == name and isinstance(teacher, ScriptedTeacher)


@pytest.mark.parametrize("name", CASES)
def test_own_press_satisfies_and_outscores_random_and_off_style_presses(
    env: RobotTaskEnv, name: str
) -> None:
    teacher = _load(name)
    _, own_policy, off_style = CASES[name]
    own = _episodes(env, f"{name} own", own_policy)
    randoms = _episodes(env, "random", lambda: random_actions)
    own_scores = [teacher.score(episode) for episode in own]
    assert all(teacher.satisfied(episode) for episode in own)
    assert min(own_scores) > max(teacher.score(episode) for episode in randoms) + 5.0
    assert not any(teacher.satisfied(episode) for episode in randoms)
    for what, policy in off_style.items():
        for episode in _episodes(env, f"{name} {what}", policy):
            assert episode.success, what  # it presses the button, only not this teacher's way
            assert not teacher.satisfied(episode), what
            assert teacher.score(episode) < min(own_scores) - 2.0, what


@pytest.mark.parametrize("name", CASES)
def test_scores_and_intents_stay_in_range(env: RobotTaskEnv, name: str) -> None:
    teacher = _load(name)
    assert isinstance(teacher, ScriptedTeacher)
    _, own_policy, off_style = CASES[name]
    labelled = {f"{name} own": own_policy, "random": lambda: random_actions}
    labelled |= {f"{name} {what}": policy for what, policy in off_style.items()}
    for label, policy in labelled.items():
        for episode in _episodes(env, label, policy):
            intent = teacher.intent(episode)
            assert intent.shape == (len(episode),)
            assert np.all((intent >= 0.0) & (intent <= 1.0))
            assert 0.0 <= teacher.score(episode) <= 10.0


def test_tip_vertical_wide_orders_episodes_as_tip_vertical_on_a_wider_low_end() -> None:
    # Session 12's test of the scale against the noise: only the score differs, through a
    # strictly increasing map, so the intent (and a --reward true run), satisfied and the order
    # of any two episodes are tip_vertical's, while low scores spread.
    from custom_behaviors.teachers.tip_vertical import TipVertical
    from tests.episode_factory import random_wander_episode, side_press_episode, tip_press_episode

    path = f"{TEACHERS / 'tip_vertical_wide.py:TipVerticalWide'}"
    wide, base = load_teacher(path), TipVertical()
    assert wide.name == "tip_vertical_wide" and isinstance(wide, ScriptedTeacher)
    rng = np.random.default_rng(0)
    makers = (random_wander_episode, side_press_episode, tip_press_episode)
    episodes = [make(rng) for make in makers]
    for episode in episodes:
        np.testing.assert_array_equal(wide.intent(episode), base.intent(episode))
        assert wide.satisfied(episode) == base.satisfied(episode)
        assert 0.0 <= wide.score(episode) <= 10.0
    base_scores = [base.score(e) for e in episodes]
    wide_scores = [wide.score(e) for e in episodes]
    assert np.argsort(base_scores).tolist() == np.argsort(wide_scores).tolist()
    # The map by hand: 10 ln(1 + 2 s) / ln 21; ends fixed, 1 point -> 3.6, steeper below 3.
    widen = sys.modules[type(wide).__module__].widen
    assert widen(0.0) == 0.0 and widen(10.0) == pytest.approx(10.0)
    assert widen(1.0) == pytest.approx(10 * np.log(3) / np.log(21))
    assert widen(1.5) - widen(0.5) > 2 * (1.5 - 0.5)


def test_tip_vertical_style_first_scores_every_episode_in_the_style_above_every_miss(
    env: RobotTaskEnv,
) -> None:
    # tip_vertical pays for the time pressed, so its late and brief presses in the style score
    # at or below a hover; this teacher lifts the style onto 5-10 and caps the rest at 4.5.
    from custom_behaviors.reference_episodes import brief, hover, late
    from custom_behaviors.teachers.tip_vertical import TipVertical

    path = f"{TEACHERS / 'tip_vertical_style_first.py:TipVerticalStyleFirst'}"
    first, base = load_teacher(path), TipVertical()
    assert first.name == "tip_vertical_style_first" and isinstance(first, ScriptedTeacher)
    in_style = [run_episode(env, p, seed=0) for p in (tip_press, late(tip_press), brief(tip_press))]
    misses = [run_episode(env, p, seed=0) for p in (hover, fingertip_press(30.0), random_actions)]
    for episode in in_style + misses:
        np.testing.assert_array_equal(first.intent(episode), base.intent(episode))
        assert first.satisfied(episode) == base.satisfied(episode)
    assert all(base.satisfied(e) for e in in_style) and not any(base.satisfied(e) for e in misses)
    style_scores = [first.score(e) for e in in_style]
    assert base.score(in_style[1]) < base.score(misses[0])  # tip_vertical: late press < hover
    assert min(style_scores) >= 5.0 > 4.5 >= max(first.score(e) for e in misses)
    # By hand: 5 + s / 2 in the style, s (up to 4.5) otherwise, s being tip_vertical's score.
    for episode, score in zip(in_style, style_scores, strict=True):
        assert score == pytest.approx(5.0 + base.score(episode) / 2)
    assert first.score(misses[0]) == pytest.approx(base.score(misses[0]))  # the hover, 3.8
    assert base.score(misses[1]) == 10.0 and first.score(misses[1]) == 4.5  # tilted 30 degrees
