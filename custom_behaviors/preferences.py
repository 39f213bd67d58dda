"""A teacher's answers to preference queries: which of two segments is more its way.

The PEBBLE baseline (`--feedback preferences`) asks about pairs of segments (`segment`) instead
of scoring whole episodes. An answer is 0 (segment a), 1 (segment b), 0.5 (equal) or None (a
skip): the probability that b is preferred, which is also its Bradley-Terry target.

A scripted teacher answers as BPref's scripted teacher does with its reward (Lee et al., 2021,
"B-Pref"): each segment's return is its intent summed over the segment, and the imperfections
of `--teacher-noise` follow BPref's rules, thresholds relative to a margin, the mean segment
return:
- ``skip:P``: skip a query whose two returns are both at most P x margin;
- ``equal:E``: "equal" when the two returns differ by less than E x margin;
- ``myopic:G``: compare the returns with step t of L weighted by G^(L-1-t);
- ``mistake:E``: flip the answer with probability E ("equal" stays equal).
BPref takes the margin from the true returns of the last training episodes; here it is the
mean return of the round's segments, which come from those episodes, so that the rule needs
nothing the teacher was not asked about. Any other teacher answers with `Teacher.prefer` (by
default from its two scores); then skip is a draw with probability P, mistake flips as above,
and equal (which needs returns) is refused.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from numbers import Real

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import ScriptedTeacher, Teacher, TeacherFailed, check_intent
from custom_behaviors.teacher_models import Imperfection, ImperfectTeacher, without_noise

ANSWERS = (0.0, 0.5, 1.0)  # a, equal, b: the probability that b is preferred


def segment(record: EpisodeRecord, start: int, length: int) -> EpisodeRecord:
    """Steps [start, start + length) of an episode, as a record of its own."""
    if not (0 <= start and start + length <= len(record) and length >= 1):
        raise ValueError(
            f"segment [{start}, {start + length}) is not inside an episode of {len(record)} steps"
        )
    cut = slice(start, start + length)
    values = {}
    for entry in fields(EpisodeRecord):
        value = getattr(record, entry.name)
        empty = isinstance(value, np.ndarray) and value.shape[0] == 0  # e.g. no joint positions
        values[entry.name] = value if empty else value[cut]
    return EpisodeRecord(**values)


def validate_preference(teacher_name: str, value: object) -> float | None:
    """`value` as an answer 0.0, 0.5 or 1.0, or None (a skip). Raises UserError otherwise."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real) or value not in ANSWERS:
        raise UserError(
            f"teacher {teacher_name!r} answered the preference {value!r}; an answer must be 0 "
            "(the first segment), 1 (the second), 0.5 (equal), or None to skip"
        )
    return float(value)


def _imperfections(teacher: Teacher) -> tuple[Imperfection, ...]:
    return teacher.chain if isinstance(teacher, ImperfectTeacher) else ()


def _answers_by_returns(teacher: Teacher) -> ScriptedTeacher | None:
    """The scripted teacher whose intent sums answer, unless it overrides `prefer` itself."""
    base = without_noise(teacher)
    if isinstance(base, ScriptedTeacher) and type(base).prefer is ScriptedTeacher.prefer:
        return base
    return None


def check_preference_teacher(teacher: Teacher) -> None:
    """Refuse an imperfection the teacher cannot have under preferences (before a run starts)."""
    if _answers_by_returns(teacher) is None and any(
        step.kind == "equal" for step in _imperfections(teacher)
    ):
        raise UserError(
            f"--teacher-noise equal:E compares segment returns; teacher "
            f"{without_noise(teacher).name!r} answers with its own prefer(), which has none "
            "(only scripted teachers do)"
        )


def segment_return(teacher: ScriptedTeacher, record: EpisodeRecord, discount: float = 1.0) -> float:
    """The intent summed over the segment, step t of L weighted by discount^(L-1-t)."""
    intent = check_intent(teacher.name, teacher.intent(record), len(record))
    weights = discount ** np.arange(len(intent) - 1, -1, -1, dtype=np.float64)
    return float(weights @ intent)


def answer_queries(
    teacher: Teacher,
    pairs: list[tuple[EpisodeRecord, EpisodeRecord]],
    commit: Callable[[int, float | None], None],
) -> None:
    """The teacher's answers to one round of queries (see the module docstring), each handed to
    `commit(n, answer)` as soon as it is known, in order: a teacher that raises at query n has
    had every earlier answer committed. An exception in the teacher's own code becomes
    TeacherFailed naming the teacher."""
    try:
        _answer(teacher, pairs, commit)
    except (UserError, TeacherFailed):
        raise
    except Exception as error:  # a bug in a plugin's prefer, score or intent
        raise TeacherFailed(
            f"teacher {teacher.name!r} raised while answering a preference query: "
            f"{type(error).__name__}: {error}"
        ) from error


def _answer(
    teacher: Teacher,
    pairs: list[tuple[EpisodeRecord, EpisodeRecord]],
    commit: Callable[[int, float | None], None],
) -> None:
    if not pairs:
        return
    chain = {step.kind: float(step.value or 0.0) for step in _imperfections(teacher)}
    rng = teacher.rng if isinstance(teacher, ImperfectTeacher) else None

    def imperfect(answer: float | None) -> float | None:
        if answer is not None and "mistake" in chain and rng.random() < chain["mistake"]:
            return answer if answer == 0.5 else 1.0 - answer  # "equal" stays equal
        return answer

    scripted = _answers_by_returns(teacher)
    if scripted is None:  # the teacher's own prefer(), one query at a time
        for n, (a, b) in enumerate(pairs):
            answer = validate_preference(teacher.name, without_noise(teacher).prefer(a, b))
            if "skip" in chain and rng.random() < chain["skip"]:
                answer = None
            commit(n, imperfect(answer))
        return
    # BPref's thresholds are relative to the round's returns: all of them first.
    returns = np.array([[segment_return(scripted, s) for s in pair] for pair in pairs])
    margin = float(returns.mean())
    discount = chain.get("myopic", 1.0)
    seen = returns
    if discount != 1.0:
        seen = np.array([[segment_return(scripted, s, discount) for s in pair] for pair in pairs])
    for n, ((ret_a, ret_b), (seen_a, seen_b)) in enumerate(zip(returns, seen)):
        answer: float | None = 0.5 if seen_a == seen_b else float(seen_b > seen_a)
        if "equal" in chain and abs(ret_a - ret_b) < chain["equal"] * margin:
            answer = 0.5  # BPref: on the undiscounted returns
        if "skip" in chain and max(ret_a, ret_b) <= chain["skip"] * margin:
            answer = None
        commit(n, imperfect(answer))
