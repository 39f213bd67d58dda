"""The teacher contract: checked when a class is defined, when loaded, and on every score."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import (
    ScriptedTeacher,
    Teacher,
    check_intent,
    load_teacher,
    load_teacher_class,
    validate_score,
)
from custom_behaviors.teachers.tip_vertical import TipVertical
from tests.episode_factory import random_wander_episode, tip_press_episode


class ConstantIntent(ScriptedTeacher):
    """A scripted teacher whose intent is the same at every step."""

    name = "constant"
    description = "the same intent at every step"

    def __init__(self, level: float = 0.5) -> None:
        self.level = level

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        return np.full(len(episode), self.level)


# --- checked at definition --------------------------------------------------------------------


def test_a_class_without_a_name_is_refused_at_definition_naming_the_class() -> None:
    with pytest.raises(TypeError, match=r"Nameless.*'name'"):

        class Nameless(Teacher):
            description = "no name"

            def score(self, episode: EpisodeRecord) -> float:
                return 5.0


@pytest.mark.parametrize("description", ["", "   ", None, "two\nlines"])
def test_a_bad_description_is_refused_at_definition(description: object) -> None:
    body = {"name": "described", "description": description, "score": lambda self, episode: 5.0}
    with pytest.raises(TypeError, match=r"Described.*'description'"):
        type("Described", (Teacher,), body)


def test_a_score_that_is_not_a_method_is_refused_at_definition() -> None:
    with pytest.raises(TypeError, match=r"Uncallable.*'score'"):
        type("Uncallable", (Teacher,), {"name": "u", "description": "d", "score": 5.0})


def test_a_named_class_that_leaves_score_abstract_is_refused_at_definition() -> None:
    with pytest.raises(TypeError, match=r"Unfinished.*'unfinished'.*score"):
        type("Unfinished", (Teacher,), {"name": "unfinished", "description": "d"})
    with pytest.raises(TypeError, match=r"NoIntent.*intent"):
        type("NoIntent", (ScriptedTeacher,), {"name": "no_intent", "description": "d"})


def test_an_abstract_intermediate_base_needs_no_name() -> None:
    class MyBase(ScriptedTeacher):
        extra: int = 1

    class Mine(MyBase):
        name = "mine"
        description = "built on an intermediate base"

        def intent(self, episode: EpisodeRecord) -> np.ndarray:
            return np.zeros(len(episode))

    assert Mine().score(tip_press_episode(np.random.default_rng(0))) == 0.0


@pytest.mark.parametrize("full", [0.0, -0.5, 1.5, "0.7", True])
def test_full_marks_intent_must_lie_in_0_1(full: object) -> None:
    body = {"name": "f", "description": "d", "full_marks_intent": full, "intent": lambda s, e: 0}
    with pytest.raises(TypeError, match="full_marks_intent"):
        type("FullMarks", (ScriptedTeacher,), body)


# --- scores -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value",
    [float("nan"), float("inf"), -float("inf"), -0.1, 11, 10.0001, "7", True, [7], np.array([3.0])],
)
def test_validate_score_refuses_bad_values_naming_teacher_and_value(value: object) -> None:
    with pytest.raises(UserError) as caught:
        validate_score("side_press", value)
    message = str(caught.value)
    assert "'side_press'" in message
    assert repr(value) in message
    assert "[0, 10]" in message and "None" in message


@pytest.mark.parametrize("value", [0, 10, 7, 3.5, np.float32(2.5), np.int64(9)])
def test_validate_score_accepts_numbers_in_range_as_float(value: object) -> None:
    result = validate_score("tip_vertical", value)
    assert isinstance(result, float) and result == float(value)


def test_validate_score_keeps_a_skip() -> None:
    assert validate_score("tip_vertical", None) is None


def test_the_default_satisfied_is_task_success() -> None:
    rng = np.random.default_rng(0)
    teacher = ConstantIntent()
    assert teacher.satisfied(tip_press_episode(rng)) is True
    assert teacher.satisfied(random_wander_episode(rng)) is False


@pytest.mark.parametrize(
    ("level", "expected"),
    [
        (0.0, 0.0),
        (ScriptedTeacher.full_marks_intent / 2, 5.0),
        (ScriptedTeacher.full_marks_intent, 10.0),
        (1.0, 10.0),
    ],
)
def test_a_scripted_score_is_the_mean_intent_mapped_to_0_10_and_clipped(
    level: float, expected: float
) -> None:
    episode = random_wander_episode(np.random.default_rng(0))
    assert ConstantIntent(level).score(episode) == pytest.approx(expected)


def test_a_scripted_score_uses_the_mean_over_steps() -> None:
    class HalfPressed(ConstantIntent):
        name = "half"

        def intent(self, episode: EpisodeRecord) -> np.ndarray:
            return (np.arange(len(episode)) >= len(episode) // 2) * 0.52

    episode = random_wander_episode(np.random.default_rng(0))
    assert HalfPressed().score(episode) == pytest.approx(
        10 * 0.26 / ScriptedTeacher.full_marks_intent
    )


@pytest.mark.parametrize(
    ("intent", "match"),
    [
        (np.zeros(99), r"shape \(100,\)"),
        (np.zeros((100, 1)), "shape"),
        (np.full(100, 1.5), r"\[0, 1\].*1\.5"),
        (np.full(100, np.nan), "nan"),
    ],
)
def test_a_bad_intent_is_refused_naming_the_teacher(intent: np.ndarray, match: str) -> None:
    class Broken(ConstantIntent):
        name = "broken_intent"

        def intent(self, episode: EpisodeRecord) -> np.ndarray:
            return intent

    with pytest.raises(UserError, match=rf"'broken_intent'.*{match}"):
        Broken().score(random_wander_episode(np.random.default_rng(0)))


def test_check_intent_clips_round_off() -> None:
    checked = check_intent("t", np.array([-1e-9, 0.5, 1 + 1e-9]), 3)
    assert checked.min() == 0.0 and checked.max() == 1.0


# --- checked at load --------------------------------------------------------------------------


def test_built_in_teachers_load_by_name() -> None:
    teacher = load_teacher("tip_vertical")
    assert isinstance(teacher, TipVertical) and teacher.name == "tip_vertical"
    assert load_teacher_class("side_press").name == "side_press"


def test_loading_something_that_is_not_a_teacher_names_the_plugin(tmp_path: Path) -> None:
    plugin = tmp_path / "not_teacher.py"
    plugin.write_text("class Scorer:\n    name = 'x'\n\ndef helper():\n    return 1\n")
    for attr in ("Scorer", "helper"):
        with pytest.raises(
            UserError, match=rf"not_teacher\.py:{attr}'.*not a teacher class.*Teacher"
        ):
            load_teacher(f"{plugin}:{attr}")


def test_loading_an_abstract_teacher_is_refused() -> None:
    with pytest.raises(UserError, match=r"abstract.*intent"):
        load_teacher("custom_behaviors.teacher:ScriptedTeacher")


def test_wrong_constructor_arguments_are_a_user_error() -> None:
    with pytest.raises(
        UserError, match=r"'tip_vertical' could not be built with \{'colour': 'red'\}"
    ):
        load_teacher("tip_vertical", colour="red")


def test_an_instance_that_blanks_its_name_is_refused_at_load(tmp_path: Path) -> None:
    plugin = tmp_path / "blank.py"
    plugin.write_text(
        "from custom_behaviors.teacher import Teacher\n"
        "class Blank(Teacher):\n"
        "    name = 'blank'\n"
        "    description = 'blanks its name when built'\n"
        "    def __init__(self):\n"
        "        self.name = ''\n"
        "    def score(self, episode):\n"
        "        return 5.0\n"
    )
    with pytest.raises(UserError, match=r"breaks the contract.*'name'"):
        load_teacher(f"{plugin}:Blank")
