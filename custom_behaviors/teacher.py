"""The teacher contract: whoever scores whole episodes 0-10, a script or a person.

A teacher sees an `EpisodeRecord` (privileged truth, never the learned reward) and returns a
score in [0, 10], or None to skip the episode. The contract is checked twice: when a teacher
class is defined (`Teacher.__init_subclass__`), so a broken plugin fails at import and not deep
in training; and when a teacher is loaded by spec (`load_teacher`), which names the plugin.

`ScriptedTeacher` is the base for teachers written as a per-step intent in [0, 1]: the score is
the intent averaged over the episode, mapped linearly to 0-10 and clipped. The same per-step
intent is what the rerun view draws beside the learned reward, and what `--reward true` uses as
the per-step reward.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Real
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from custom_behaviors import registry
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError

SCORE_MIN = 0.0  # the score scale of the method (0-10, as in the paper)
SCORE_MAX = 10.0
SCORE_EQUALITY_BAND = 0.2  # scores closer than this are a tie (the labels' band, paper)
INTENT_TOLERANCE = 1e-6  # float round-off allowed outside [0, 1] before an intent is refused


@dataclass(frozen=True)
class RoundEpisode:
    """One episode of a scoring round, stored in the scoring buffer before it is asked about."""

    trajectory_id: int  # its row in the scoring buffer
    episode_index: int  # the training loop's episode number
    states: np.ndarray  # (T, obs_dim) observations as stored: what survives a killed process
    actions: np.ndarray  # (T, act_dim) as stored
    record: EpisodeRecord | None  # None when asked again after a resume: the kill lost it

    @property
    def name(self) -> str:
        """How messages name it: "episode 12", or "example 3" for a scripted example scored
        before training (`--example-episodes`), stored as episode -3."""
        if self.episode_index < 0:
            return f"example {-self.episode_index}"
        return f"episode {self.episode_index}"


@dataclass(frozen=True)
class ScoringRound:
    """What the training loop hands `Teacher.score_round`: training waits until it returns."""

    number: int  # scoring rounds of this run so far, this one included
    episodes: tuple[RoundEpisode, ...]
    buffer_path: Path  # the scoring buffer (SQLite); its folder is the run directory
    # Validates one answer (a score in [0, 10], or None to skip) and commits it at once.
    answer: Callable[[RoundEpisode, float | None], None]
    # r_theta's return of a stored trajectory (states, actions); 0 before its first update.
    predicted_return: Callable[[np.ndarray, np.ndarray], float]
    switch_to_stage2: Callable[[], None]  # the schedule's slower stage, now and for good
    # The episodes were answered before and are asked about once more (`--recheck-scores`):
    # each answer, a repeat of the first included, is a revision; a skip keeps the first.
    again: bool = False


class Teacher(abc.ABC):
    """Scores whole episodes 0-10 in its own style.

    Subclasses set the class attributes `name` (how it is chosen: `--teacher NAME`) and
    `description` (one line, shown by `custom-behaviors teachers`), and implement `score`.
    `satisfied` is the style's own success test, used for the metric 'style success'; by
    default it is plain task success.

    At each scoring round the training loop stores the chosen episodes in the scoring buffer,
    unanswered, then calls `score_round` once and waits; by default that calls `score` on each
    episode in turn. Evaluation calls `score` and `satisfied` on every evaluation episode.
    """

    name: str  # set on the class; a wrapper (e.g. ImperfectTeacher) may refine it per instance
    description: str
    # A person at a page: answers only through `score_round` (writing to the scoring buffer
    # itself), sees a stored trajectory as a video, so a resumed run asks it again about episodes
    # a killed round left unanswered, and cannot judge an episode alone (eval leaves it out).
    interactive: ClassVar[bool] = False
    # An interactive teacher can be asked again about episodes it answered (ScoringRound.again).
    # A program always can: the default `score_round` scores each episode once more.
    answers_again: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        abstract = _abstract_methods(cls)
        if abstract:
            if "name" in cls.__dict__:  # names itself like a finished teacher, yet is not one
                raise TypeError(
                    f"teacher class {cls.__qualname__} (name {cls.__dict__['name']!r}) does not "
                    f"implement {', '.join(sorted(abstract))}"
                )
            return  # an intermediate base such as ScriptedTeacher: checked in its subclasses
        problem = contract_problem(cls)
        if problem:
            raise TypeError(f"teacher class {cls.__qualname__}: {problem}")

    @abc.abstractmethod
    def score(self, episode: EpisodeRecord) -> float | None:
        """The episode's score in [0, 10] (higher: more the teacher's way), or None to skip it."""

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """The style's own success test (metric 'style success'). Default: the task succeeded."""
        return episode.success

    def prefer(self, a: EpisodeRecord, b: EpisodeRecord) -> float | None:
        """Which of two segments is more the teacher's way (`--feedback preferences`): 0 for a,
        1 for b, 0.5 for equal, None to skip. Default, for a teacher that only scores: its two
        scores of the segments, equal when they are within the labels' 0.2 band, a skip when
        it skips either."""
        score_a, score_b = self.score(a), self.score(b)
        if score_a is None or score_b is None:
            return None
        if abs(score_a - score_b) < SCORE_EQUALITY_BAND:
            return 0.5
        return 1.0 if score_b > score_a else 0.0

    def score_round(self, scoring: ScoringRound) -> None:
        """Answer a scoring round; called once a round, after its episodes are stored.

        Default: `score` each episode in order and commit each answer before the next is asked,
        exactly as a script always was. An episode without its record (asked again after a
        resume) is left unanswered: a script needs the whole record, which the kill lost.
        """
        for episode in scoring.episodes:
            if episode.record is not None:
                scoring.answer(episode, ask_score(self, episode.record, episode.name))

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"


def _abstract_methods(cls: type) -> set[str]:
    """Abstract methods left on `cls`; ABCMeta computes these only after __init_subclass__."""
    candidates = set(vars(cls))
    for base in cls.__mro__[1:]:  # __abstractmethods__ is per class, not inherited
        candidates |= set(getattr(base, "__abstractmethods__", ()))
    return {
        attr
        for attr in candidates
        if getattr(getattr(cls, attr, None), "__isabstractmethod__", False)
    }


def contract_problem(teacher: object) -> str | None:
    """What breaks the teacher contract on a class or instance, in words; None if nothing."""
    texts = {attr: getattr(teacher, attr, None) for attr in ("name", "description")}
    for attr, value in texts.items():
        if not isinstance(value, str) or not value.strip():
            return f"{attr!r} must be a non-empty string, got {value!r}"
    description = str(texts["description"])
    if "\n" in description.strip():
        return f"'description' must be one line, got {description!r}"
    for attr in ("score", "satisfied", "score_round", "prefer"):
        if not callable(getattr(teacher, attr, None)):
            return f"{attr!r} must be a method, got {getattr(teacher, attr, None)!r}"
    return None


def load_teacher_class(spec: str) -> type[Teacher]:
    """The Teacher subclass a spec names, without instantiating it.

    `spec` is a registered name (entry point group `custom_behaviors.teachers`),
    `package.module:Class` or `path/to/file.py:Class`. Raises UserError naming the plugin if it
    is unknown, fails to import, or is not a Teacher subclass.
    """
    loaded = registry.load("teachers", spec)
    if not (isinstance(loaded, type) and issubclass(loaded, Teacher)):
        raise UserError(
            f"teacher {spec!r} is {loaded!r}, not a teacher class; expected a subclass of "
            f"custom_behaviors.teacher.Teacher (or ScriptedTeacher) with a name, a one-line "
            f"description and score(episode) -> float | None"
        )
    if _abstract_methods(loaded):
        raise UserError(
            f"teacher {spec!r} ({loaded.__qualname__}) is abstract: it does not implement "
            f"{', '.join(sorted(_abstract_methods(loaded)))}"
        )
    return loaded


def load_teacher(spec: str, **kwargs: Any) -> Teacher:
    """A teacher instance from a spec (see `load_teacher_class`), built with `kwargs`.

    Raises UserError naming the plugin if it cannot be loaded or built, or if the instance
    breaks the contract (e.g. its constructor blanked its name).
    """
    cls = load_teacher_class(spec)
    try:
        teacher = cls(**kwargs)
    except TypeError as error:  # wrong keyword arguments for this teacher's constructor
        raise UserError(f"teacher {spec!r} could not be built with {kwargs!r}: {error}") from error
    problem = contract_problem(teacher)
    if problem:
        raise UserError(f"teacher {spec!r} ({cls.__qualname__}) breaks the contract: {problem}")
    return teacher


class TeacherFailed(UserError):
    """The teacher's own code raised: its bug, reported as a message naming it, not a traceback."""


def ask_score(teacher: Teacher, episode: EpisodeRecord, what: str) -> float | None:
    """`teacher.score(episode)`, with an exception from the teacher's code turned into
    TeacherFailed naming the teacher, `what` was being scored (e.g. "episode 12") and the error.
    The score itself is checked where it is stored (`validate_score`)."""
    try:
        return teacher.score(episode)
    except Exception as error:  # any bug in a plugin
        raise TeacherFailed(
            f"teacher {teacher.name!r} raised while scoring {what}: {type(error).__name__}: {error}"
        ) from error


def validate_score(teacher_name: str, value: object) -> float | None:
    """`value` as a float score in [0, 10], or None (a skip). Raises UserError otherwise.

    The training loop calls this on every score before storing it: a NaN or out-of-range score
    would poison the scoring buffer's priorities (s^beta) and the labels.
    """
    if value is None:
        return None
    expected = f"a score must be a number in [{SCORE_MIN:g}, {SCORE_MAX:g}], or None to skip"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise UserError(
            f"teacher {teacher_name!r} gave the score {value!r} ({type(value).__name__}); "
            f"{expected}"
        )
    score = float(value)
    if not math.isfinite(score) or not SCORE_MIN <= score <= SCORE_MAX:
        raise UserError(f"teacher {teacher_name!r} gave the score {value!r}; {expected}")
    return score


def check_intent(teacher_name: str, intent: object, steps: int) -> np.ndarray:
    """A scripted teacher's per-step intent as a float array of shape (steps,), within [0, 1].

    Raises UserError naming the teacher if the shape is wrong or a value is NaN or outside
    [0, 1] (beyond round-off, which is clipped).
    """
    values = np.asarray(intent, dtype=np.float64)
    if values.shape != (steps,):
        raise UserError(
            f"teacher {teacher_name!r}: intent must have one value per step, shape ({steps},), "
            f"got shape {values.shape}"
        )
    bad = ~np.isfinite(values) | (values < -INTENT_TOLERANCE) | (values > 1 + INTENT_TOLERANCE)
    if np.any(bad):
        step = int(np.flatnonzero(bad)[0])
        raise UserError(
            f"teacher {teacher_name!r}: intent must lie in [0, 1], got {values[step]!r} "
            f"at step {step}"
        )
    return np.clip(values, 0.0, 1.0)


class ScriptedTeacher(Teacher):
    """A teacher written as a dense per-step intent in [0, 1].

    score = clip(10 * mean(intent) / full_marks_intent, 0, 10): a linear map from the mean
    intent (0 -> 0, full_marks_intent -> 10), clipped. `full_marks_intent` is below 1 because
    even a perfect episode spends its first steps reaching the button, at low intent.

    Subclasses implement `intent`; it must grow smoothly with progress toward doing the task the
    teacher's way, since an RL agent maximising its per-step sum must learn the style.
    """

    # A clean press from step ~35 of 100, held, averages ~0.66 with its approach: full marks.
    # A press at step 40 that is 10 % off the ideal intent still scores ~8.5.
    full_marks_intent: ClassVar[float] = 0.65

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        full = cls.full_marks_intent
        if isinstance(full, bool) or not isinstance(full, Real) or not 0.0 < full <= 1.0:
            raise TypeError(
                f"teacher class {cls.__qualname__}: full_marks_intent must be a number in (0, 1], "
                f"got {full!r}"
            )

    @abc.abstractmethod
    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent in [0, 1], shape (T,): how far step t is along the teacher's way."""

    def prefer(self, a: EpisodeRecord, b: EpisodeRecord) -> float | None:
        """BPref's scripted teacher: the segment with the larger intent sum (0 for a, 1 for b;
        0.5 for an exact tie)."""
        sum_a = check_intent(self.name, self.intent(a), len(a)).sum()
        sum_b = check_intent(self.name, self.intent(b), len(b)).sum()
        return 0.5 if sum_a == sum_b else float(sum_b > sum_a)

    def score(self, episode: EpisodeRecord) -> float:
        """clip(10 * mean intent / full_marks_intent, 0, 10); never skips."""
        intent = check_intent(self.name, self.intent(episode), len(episode))
        return float(
            np.clip(SCORE_MAX * intent.mean() / self.full_marks_intent, SCORE_MIN, SCORE_MAX)
        )
