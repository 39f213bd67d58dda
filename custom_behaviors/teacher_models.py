"""Imperfect teachers: any teacher's scores passed through a chain of realistic imperfections.

People give whole numbers, misjudge some episodes, remember an episode's end better than its
start, and pass on some. `--teacher-noise` names the imperfections, applied left to right:

- ``gauss:S2``: add N(0, S2) to the 0-10 score, round to half points (the paper's noisy teacher;
  a bare number such as ``0.8`` means ``gauss:0.8``);
- ``integer``: round to whole points;
- ``mistake:E``: with probability E, replace the score by a uniform draw on 0-10 (BPref's
  "mistake" teacher, for scores);
- ``myopic:G``: score the episode with step t weighted by G^(T-t) (BPref's "myopic"); it
  rescores the intent, so it needs a scripted teacher and comes first;
- ``skip:P``: with probability P, skip the episode;
- ``equal:E`` (preferences only): answer "equal" when two segments' returns differ by less than
  E times the mean segment return (BPref's ``teacher_eps_equal``). Under ``--feedback
  preferences`` skip and mistake follow BPref too (`custom_behaviors.preferences`).

e.g. ``gauss:0.4,integer,mistake:0.1``. All draws come from one seeded generator that a
checkpoint keeps (`state_dict`), so a resumed run draws what an unbroken one would. `satisfied`
stays the wrapped teacher's: evaluation judges without imperfections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import SCORE_MAX, SCORE_MIN, ScriptedTeacher, Teacher, check_intent

SCORE_STEP = 0.5  # gaussian-noisy scores are rounded to half points, like a person scoring 0-10

# What each model's number means, and the range it must lie in (None: the model takes none).
MODELS: dict[str, tuple[str, float, float] | None] = {
    "gauss": ("a variance >= 0 (the paper uses 0.4 and 0.8)", 0.0, math.inf),
    "integer": None,
    "mistake": ("a probability in 0-1", 0.0, 1.0),
    "myopic": ("a discount in (0, 1]", 1e-12, 1.0),
    "skip": ("a probability in 0-1", 0.0, 1.0),
    "equal": ("a fraction >= 0 of the mean segment return (BPref uses 0.1)", 0.0, math.inf),
}


@dataclass(frozen=True)
class Imperfection:
    kind: str  # a key of MODELS
    value: float | None = None

    def __str__(self) -> str:
        return self.kind if self.value is None else f"{self.kind}:{self.value:g}"


def parse_imperfections(spec: str | float) -> tuple[Imperfection, ...]:
    """The chain a `--teacher-noise` spec names; () for "", "0", "none" or 0. Raises UserError
    naming the part that is wrong and what was expected."""
    if isinstance(spec, Real) and not isinstance(spec, bool):
        spec = f"gauss:{float(spec)!r}" if float(spec) != 0 else ""
    if not isinstance(spec, str):
        raise UserError(f"--teacher-noise {spec!r}: expected a spec such as 'gauss:0.8,integer'")
    text = spec.strip()
    if text.lower() in ("", "0", "0.0", "none"):
        return ()
    chain = []
    for part in (p.strip() for p in text.split(",")):
        kind, _, number = part.partition(":")
        if _is_number(part):  # today's `--teacher-noise 0.8`
            kind, number = "gauss", part
        if kind not in MODELS:
            raise UserError(
                f"--teacher-noise {spec!r}: unknown imperfection {kind!r}; expected "
                f"{', '.join(MODELS)} (e.g. 'gauss:0.4,integer,mistake:0.1')"
            )
        chain.append(_parsed(spec, kind, number))
    if any(step.kind == "myopic" for step in chain[1:]):
        raise UserError(f"--teacher-noise {spec!r}: myopic rescores the episode, so it comes first")
    return tuple(chain)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parsed(spec: str, kind: str, number: str) -> Imperfection:
    meaning = MODELS[kind]
    if meaning is None:
        if number:
            raise UserError(
                f"--teacher-noise {spec!r}: {kind} takes no number, got {kind}:{number}"
            )
        return Imperfection(kind)
    expected, low, high = meaning
    try:
        value = float(number)
    except ValueError:
        raise UserError(
            f"--teacher-noise {spec!r}: {kind} needs {expected}, e.g. {kind}:0.1"
        ) from None
    if not math.isfinite(value) or not low <= value <= high:
        raise UserError(
            f"--teacher-noise {spec!r}: {kind}:{number} is out of range; expected {expected}"
        )
    return Imperfection(kind, value)


class ImperfectTeacher(Teacher):
    """Another teacher's scores through a chain of imperfections (see the module docstring)."""

    name = "imperfect"  # replaced per instance, e.g. "side_press+gauss:0.4,integer"
    description = "another teacher's scores with human-like imperfections"

    def __init__(self, teacher: Teacher, spec: str | float, seed: int | None = 0) -> None:
        self.teacher = teacher
        self.chain = parse_imperfections(spec)
        if not self.chain:
            raise UserError(f"--teacher-noise {spec!r} names no imperfection; leave it out instead")
        if self.chain[0].kind == "myopic" and not isinstance(teacher, ScriptedTeacher):
            raise UserError(
                f"--teacher-noise myopic rescores the per-step intent; teacher {teacher.name!r} "
                f"has none (only scripted teachers do)"
            )
        self.spec = ",".join(str(step) for step in self.chain)
        self.name = f"{teacher.name}+{self.spec}"
        self.description = f"{teacher.description} ({self.spec})"
        self._rng = np.random.default_rng(seed)

    @property
    def rng(self) -> np.random.Generator:
        """The one generator every imperfection draws from (preference answers too)."""
        return self._rng

    def state_dict(self) -> dict[str, Any]:
        """The generator's state, for a checkpoint: a resumed run draws the same imperfections."""
        return {"rng": self._rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._rng.bit_generator.state = state["rng"]

    def score(self, episode: EpisodeRecord) -> float | None:
        chain = self.chain
        if chain[0].kind == "myopic":
            score: float | None = self._myopic_score(episode, float(chain[0].value))
            chain = chain[1:]
        else:
            score = self.teacher.score(episode)
        return self._through(chain, score)

    def _through(self, chain: tuple[Imperfection, ...], score: float | None) -> float | None:
        """A score through `chain` (score-level imperfections; myopic needs the episode)."""
        for step in chain:
            if score is None:
                return None  # a skip stays a skip
            score = self.apply(step, score)
        return (
            None if score is None else float(np.clip(score, SCORE_MIN, SCORE_MAX)) + 0.0
        )  # no -0.0

    def imperfect(self, score: float | None) -> float | None:
        """An exact score as this teacher would give it: for replaying scores already given
        (benchmarks/score_replay.py). Refused for myopic, which rescores the episode."""
        if self.chain[0].kind == "myopic":
            raise UserError(f"--teacher-noise {self.spec}: myopic needs the episode, not its score")
        return self._through(self.chain, score)

    def apply(self, step: Imperfection, score: float) -> float | None:
        """One imperfection on one score in [0, 10]."""
        if step.kind == "gauss":
            noisy = self._rng.normal(score, math.sqrt(step.value))
            return float(np.clip(SCORE_STEP * np.round(noisy / SCORE_STEP), SCORE_MIN, SCORE_MAX))
        if step.kind == "integer":
            # Half to even: after gauss's half points, half-up would add +0.25 on average.
            return float(np.round(score))
        if step.kind == "mistake":
            return (
                float(self._rng.uniform(SCORE_MIN, SCORE_MAX))
                if self._rng.random() < step.value
                else score
            )
        if step.kind == "skip":
            return None if self._rng.random() < step.value else score
        # myopic is handled in score(); equal is a preference's (custom_behaviors.preferences).
        raise ValueError(f"{step} cannot be applied to a score")

    def _myopic_score(self, episode: EpisodeRecord, discount: float) -> float:
        """The scripted score with step t of T weighted by discount^(T-1-t): the end counts most."""
        teacher = self.teacher
        assert isinstance(teacher, ScriptedTeacher)
        intent = check_intent(teacher.name, teacher.intent(episode), len(episode))
        weights = discount ** np.arange(len(intent) - 1, -1, -1, dtype=np.float64)
        mean = float(weights @ intent / weights.sum())
        return float(np.clip(SCORE_MAX * mean / teacher.full_marks_intent, SCORE_MIN, SCORE_MAX))

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """The wrapped teacher's style success test, without imperfections."""
        return self.teacher.satisfied(episode)


def make_imperfect(teacher: Teacher, spec: str | float, seed: int) -> Teacher:
    """`teacher` through the chain `spec` names, or `teacher` itself for an empty spec."""
    return ImperfectTeacher(teacher, spec, seed=seed) if parse_imperfections(spec) else teacher


def without_noise(teacher: Teacher) -> Teacher:
    """The teacher behind an `ImperfectTeacher`; any other teacher as it is."""
    return teacher.teacher if isinstance(teacher, ImperfectTeacher) else teacher
