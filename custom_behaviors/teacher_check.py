"""A teacher's scores of fixed reference episodes, and the signs that it cannot teach.

Before training, `custom-behaviors check-teacher SPEC` runs every group of
`custom_behaviors.reference_episodes.REFERENCE_GROUPS` in the default env (a few seeded episodes
each, the same button places in every group), asks the teacher for a score and `satisfied` of
each, and prints one row per group: score spread (min, median, max, on 0-10), how many scored a
full 10, how many satisfied the teacher, and the group's rank by median score. Then warnings:

- random episodes whose scores barely vary: when TIED_PAIRS_WARNING or more of their pairs
  score within the labels' equality band (a tie, 0.5 / 0.5), early training, which sees only
  such episodes, gives the reward model next to nothing to learn from;
- SATURATED_GROUPS or more groups at a median of a full 10: the teacher cannot rank them, and a
  full 10 on a group that never satisfies it cannot tell the style from a near miss;
- episodes in the style (most of a group satisfied) that score no more than a group never in
  the style, give or take the equality band: the late and brief presses stand for a learning
  policy's first presses, and a teacher that ranks a hover or a near miss with them or above
  teaches the miss. `check_references` adds late and brief versions of whichever reference
  group is the teacher's style, so a plugin style is checked as the built-in ones are;
- a `satisfied` that no reference episode reaches;
- a teacher that raises, or gives a score that is not a number in [0, 10] or None (reported
  with the teacher, the group and the error; the check goes on).
"""

from __future__ import annotations

import itertools
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.reference_episodes import (
    ReferenceGroup,
    reference_episodes,
    style_variants,
)
from custom_behaviors.reward_learning.labels import LabelConstants
from custom_behaviors.teacher import SCORE_MAX, Teacher, validate_score

EQUALITY_BAND = LabelConstants().equality_band  # scores closer than this make a tied label
TIED_PAIRS_WARNING = 2 / 3  # measured on 20 random episodes: built-ins tie 0.40-0.51 of pairs
SATURATED_GROUPS = 2  # warn when this many groups or more score a full 10 at the median
PROGRESS_DELAY_S = 2.0  # seconds before the progress bar appears (a short check shows none)


@dataclass(frozen=True)
class GroupScores:
    """What the teacher made of one reference group's episodes."""

    group: ReferenceGroup
    episodes: int
    scores: tuple[float, ...]  # the valid scores given, 0-10 (skips and failures left out)
    satisfied: int  # episodes for which `satisfied` was true
    problems: tuple[str, ...]  # one message per episode the teacher failed on

    @property
    def median(self) -> float | None:
        return statistics.median(self.scores) if self.scores else None

    @property
    def full_marks(self) -> int:
        return sum(score >= SCORE_MAX for score in self.scores)

    @property
    def skipped(self) -> int:
        return self.episodes - len(self.scores) - len(self.problems)


def run_references(
    groups: Sequence[ReferenceGroup], episodes: int, seed: int, show_progress: bool = True
) -> dict[ReferenceGroup, list[EpisodeRecord]]:
    """Each group's `episodes` reference episodes in a fresh default env (seeds seed, seed + 1,
    ...); a progress bar on stderr once it takes more than PROGRESS_DELAY_S."""
    by_group: dict[ReferenceGroup, list[EpisodeRecord]] = {group: [] for group in groups}
    env = RobotTaskEnv()
    try:
        steps = reference_episodes(env, groups, episodes, seed)
        bar = tqdm(
            steps,
            total=len(groups) * episodes,
            desc="reference episodes",
            unit="episode",
            delay=PROGRESS_DELAY_S,
            leave=False,
            disable=not show_progress,
        )
        for group, episode in bar:
            by_group[group].append(episode)
    finally:
        env.close()
    return by_group


def _judge(teacher: Teacher, episode: EpisodeRecord) -> tuple[float | None, bool]:
    """(score or None, satisfied) of one episode.

    Raises ValueError, its message naming the teacher, if the teacher's code raises or gives a
    score that is not a number in [0, 10] or None, or a `satisfied` that is not a bool.
    """
    try:
        raw = teacher.score(episode)
    except Exception as error:  # any bug in a plugin: reported, and the check goes on
        raise ValueError(
            f"teacher {teacher.name!r} raised in score(): {type(error).__name__}: {error}"
        ) from error
    try:
        score = validate_score(teacher.name, raw)
    except UserError as error:
        raise ValueError(str(error)) from error
    try:
        satisfied = teacher.satisfied(episode)
    except Exception as error:
        raise ValueError(
            f"teacher {teacher.name!r} raised in satisfied(): {type(error).__name__}: {error}"
        ) from error
    if not isinstance(satisfied, (bool, np.bool_)):
        raise ValueError(
            f"teacher {teacher.name!r}: satisfied() returned {satisfied!r}; expected True or False"
        )
    return score, bool(satisfied)


def score_references(
    teacher: Teacher, by_group: Mapping[ReferenceGroup, Sequence[EpisodeRecord]]
) -> list[GroupScores]:
    """The teacher's scores and `satisfied` of every group's episodes, in the groups' order."""
    results = []
    for group, episodes in by_group.items():
        scores, satisfied, problems = [], 0, []
        for index, episode in enumerate(episodes):
            try:
                score, pleased = _judge(teacher, episode)
            except ValueError as error:
                problems.append(f"{error} (group {group.name!r}, episode {index})")
                continue
            satisfied += pleased
            if score is not None:
                scores.append(score)
        results.append(GroupScores(group, len(episodes), tuple(scores), satisfied, tuple(problems)))
    return results


def check_references(
    teacher: Teacher,
    groups: Sequence[ReferenceGroup],
    episodes: int,
    seed: int,
    show_progress: bool = True,
) -> tuple[dict[ReferenceGroup, list[EpisodeRecord]], list[GroupScores]]:
    """Run and score `groups`, then late and brief versions of the teacher's best-scoring
    group mostly in its style, unless a group in its style has them already (the built-in
    styles' presses do): the near-miss warning then reaches a plugin style too. The episodes
    by group and the scores, the variants last."""
    by_group = run_references(groups, episodes, seed, show_progress)
    results = score_references(teacher, by_group)
    in_style = [r for r in results if 2 * r.satisfied > r.episodes and r.median is not None]
    styles = [r.group.name for r in sorted(in_style, key=lambda r: -r.median)]
    variants = style_variants(groups, styles)
    if variants:
        more = run_references(variants, episodes, seed, show_progress)
        by_group.update(more)
        results += score_references(teacher, more)
    return by_group, results


def ranks(results: Sequence[GroupScores]) -> dict[str, int]:
    """Group name to rank by median score (1: highest; equal medians to 0.01 share a rank).
    Groups without a score are left out."""
    medians = {r.group.name: round(r.median, 2) for r in results if r.median is not None}
    return {
        name: 1 + sum(other > value for other in medians.values())
        for name, value in medians.items()
    }


def rank_order(results: Sequence[GroupScores]) -> str:
    """The groups by median score, best first: 'a = b > c' (= for equal medians to 0.01)."""
    order = sorted(ranks(results).items(), key=lambda item: item[1])
    text = ""
    for index, (name, rank) in enumerate(order):
        if index:
            text += " = " if rank == order[index - 1][1] else " > "
        text += name
    return text


def _cell(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def check_table(results: Sequence[GroupScores]) -> str:
    """One aligned row per group: min, median, max score, full 10s, satisfied, rank."""
    rank_of = ranks(results)
    header = ("group", "min", "median", "max", "full 10", "satisfied", "rank", "what it does")
    rows = [header]
    for r in results:
        spread = (min(r.scores), r.median, max(r.scores)) if r.scores else (None,) * 3
        rows.append(
            (
                r.group.name,
                *(_cell(value) for value in spread),
                f"{r.full_marks}/{r.episodes}",
                f"{r.satisfied}/{r.episodes}",
                str(rank_of.get(r.group.name, "-")),
                r.group.description,
            )
        )
    widths = [max(len(row[column]) for row in rows) for column in range(len(header))]
    lines = []
    for row in rows:
        cells = [row[0].ljust(widths[0])]
        cells += [cell.rjust(width) for cell, width in zip(row[1:-1], widths[1:-1])]
        lines.append("  ".join([*cells, row[-1]]).rstrip())
    return "\n".join(lines)


def check_warnings(results: Sequence[GroupScores], random_group: str = "random") -> list[str]:
    """Where the teacher cannot teach, one message each (see the module docstring)."""
    warnings = []
    for r in results:
        if r.problems:
            more = f" (and {len(r.problems) - 1} more in this group)" if len(r.problems) > 1 else ""
            warnings.append(f"{r.problems[0]}{more}")
        if r.skipped == r.episodes:
            warnings.append(f"every {r.group.name!r} episode was skipped (score None)")
    random = next((r for r in results if r.group.name == random_group), None)
    if random is not None and len(random.scores) >= 2:
        pairs = list(itertools.combinations(random.scores, 2))
        tied = sum(abs(a - b) < EQUALITY_BAND for a, b in pairs) / len(pairs)
        if tied >= TIED_PAIRS_WARNING:
            warnings.append(
                f"random episodes barely vary: {tied:.0%} of their pairs score within the "
                f"{EQUALITY_BAND:g} equality band of the labels, a tie (scores "
                f"{min(random.scores):.2f}-{max(random.scores):.2f}). Early training sees "
                f"episodes like these, so the reward model has next to nothing to learn from; "
                f"let the score grow with progress from the start (e.g. with the distance to "
                f"the button)"
            )
    saturated = [r.group.name for r in results if r.median is not None and r.median >= SCORE_MAX]
    if len(saturated) >= SATURATED_GROUPS:
        warnings.append(
            f"{len(saturated)} groups score a full 10 at the median ({', '.join(saturated)}): "
            f"their scores do not rank them, so once the policy gets there learning stops "
            f"(a ScriptedTeacher clips mean intents above full_marks_intent to 10)"
        )
    unsatisfied = [r.group.name for r in results if r.full_marks and not r.satisfied]
    if unsatisfied:
        warnings.append(
            f"full marks without the style: {', '.join(unsatisfied)} scored a full 10 but never "
            f"satisfied the teacher: its scores cannot tell these episodes from its style"
        )
    outscored = _style_outscored(results)
    if outscored:
        warnings.append(
            f"the style does not outscore near misses: {'; '.join(outscored)}. Labels tie or "
            f"prefer the miss for such pairs (scores closer than {EQUALITY_BAND:g} tie), so they "
            f"teach the miss; a learning policy's first episodes in the style are late or brief "
            f"like these. Give the style credit that does not shrink with how late it comes or "
            f"how long it is held (e.g. a floor for satisfied episodes)"
        )
    if not any(r.satisfied for r in results):
        warnings.append(
            "satisfied() is true for no reference episode: style success would read 0 and "
            "training would never stop early; check that your style is reachable"
        )
    return warnings


def _style_outscored(results: Sequence[GroupScores], listed: int = 3) -> list[str]:
    """One entry per group mostly in the style (most episodes satisfied, median below a full
    10) that a group never in the style matches or beats at the median: "late tip press (2.86,
    3/3 satisfied) <= hover (3.79), ...", the `listed` highest such misses named. Two full 10s
    are left to the saturation warning."""
    scored = [r for r in results if r.median is not None]
    misses = sorted((r for r in scored if not r.satisfied), key=lambda r: -r.median)
    entries = []
    for r in scored:
        if 2 * r.satisfied <= r.episodes or r.median >= SCORE_MAX:
            continue
        above = [m for m in misses if m.median > r.median - EQUALITY_BAND]
        if above:
            named = ", ".join(f"{m.group.name} ({m.median:.2f})" for m in above[:listed])
            more = f" and {len(above) - listed} more" if len(above) > listed else ""
            entries.append(
                f"{r.group.name} ({r.median:.2f}, {r.satisfied}/{r.episodes} satisfied) <= "
                f"{named}{more}"
            )
    return entries
