"""What a chain of imperfections (`--teacher-noise`) keeps of a teacher's order of episodes.

The reward model learns from scores only through their order (labels from pairs), so the
question for an imperfect teacher is not how far its scores move but how many of the pairs the
teacher itself orders still come out in that order. `custom-behaviors check-teacher SPEC
--teacher-noise NOISE` scores the reference episodes with the teacher and, NOISE_DRAWS times
each, with the teacher through NOISE, and counts, over the pairs whose clean scores differ by at
least the labels' equality band:

- kept: the imperfect scores order the pair the same way;
- tied: they fall within the equality band (a 0.5 / 0.5 label: no order);
- reversed: they order it the other way;
- skipped: the imperfect teacher skipped one of the two.

Three kinds of pairs, because they stand for different moments of training: two random
episodes (the first rounds; early rounds that teach nothing were measured to trap side_press
under gauss:0.8), two episodes whose clean scores are close (a settled policy's episodes: under
`integer`, tip_vertical's rounds at 14-30k env steps scored 2, 2, 2, 2, 2 for clean scores of
about 1.5-2.5), and all pairs.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reference_episodes import ReferenceGroup
from custom_behaviors.teacher import Teacher
from custom_behaviors.teacher_check import EQUALITY_BAND
from custom_behaviors.teacher_models import make_imperfect
from custom_behaviors.training.summary import format_table

NOISE_DRAWS = 20  # imperfect scores per episode: the fractions are means over these draws
KEPT_WARNING = 0.5  # warn when fewer random pairs than this keep the teacher's order
CLOSE_POINTS = 1.0  # a settled policy's episodes differ by less than this (tip_vertical: 1.5-2.5)

# One episode's clean score and its NOISE_DRAWS imperfect scores (None: skipped).
Scored = tuple[float, tuple[float | None, ...]]


@dataclass(frozen=True)
class OrderKept:
    """How the imperfect teacher orders one kind of pair the clean teacher orders."""

    pairs: str  # which pairs, e.g. "random episodes"
    ordered: int  # pairs the clean teacher orders (its scores differ by >= EQUALITY_BAND)
    kept: float  # fractions over ordered pairs x draws; the four add up to 1
    tied: float
    reversed: float
    skipped: float


def score_with_noise(
    teacher: Teacher,
    noise: str,
    by_group: Mapping[ReferenceGroup, Sequence[EpisodeRecord]],
    seed: int = 0,
    draws: int = NOISE_DRAWS,
) -> dict[ReferenceGroup, list[Scored]]:
    """Each group's episodes with the teacher's clean score and `draws` scores through `noise`
    (one generator seeded by `seed`, so the check is the same every time). Episodes the clean
    teacher skips or fails on are left out: the main table reports those."""
    imperfect = make_imperfect(teacher, noise, seed)
    scored: dict[ReferenceGroup, list[Scored]] = {}
    for group, episodes in by_group.items():
        scored[group] = []
        for episode in episodes:
            try:
                clean = teacher.score(episode)
            except Exception:  # a broken plugin: the main table already names the error
                continue
            if clean is None:
                continue
            scored[group].append(
                (float(clean), tuple(imperfect.score(episode) for _ in range(draws)))
            )
    return scored


def _order_kept(name: str, pairs: Sequence[tuple[Scored, Scored]]) -> OrderKept:
    counts = {"kept": 0, "tied": 0, "reversed": 0, "skipped": 0}
    ordered = 0
    for (clean_a, noisy_a), (clean_b, noisy_b) in pairs:
        if abs(clean_a - clean_b) < EQUALITY_BAND:
            continue  # the teacher itself does not order this pair
        ordered += 1
        for a, b in zip(noisy_a, noisy_b):
            if a is None or b is None:
                counts["skipped"] += 1
            elif abs(a - b) < EQUALITY_BAND:
                counts["tied"] += 1
            elif (a > b) == (clean_a > clean_b):
                counts["kept"] += 1
            else:
                counts["reversed"] += 1
    total = sum(counts.values())
    return OrderKept(
        name, ordered, **{key: count / total if total else 0.0 for key, count in counts.items()}
    )


def order_kept(
    scored: Mapping[ReferenceGroup, Sequence[Scored]], random_group: str = "random"
) -> list[OrderKept]:
    """The kept / tied / reversed / skipped fractions for pairs of random episodes, for close
    pairs of any episodes (clean scores less than CLOSE_POINTS apart), and for all pairs."""
    random = [s for group, items in scored.items() if group.name == random_group for s in items]
    every = [s for items in scored.values() for s in items]
    pairs = list(itertools.combinations(every, 2))
    close = [(a, b) for a, b in pairs if abs(a[0] - b[0]) < CLOSE_POINTS]
    return [
        _order_kept("random episodes", list(itertools.combinations(random, 2))),
        _order_kept(f"close (< {CLOSE_POINTS:g} point apart)", close),
        _order_kept("all episodes", pairs),
    ]


def order_table(rows: Sequence[OrderKept]) -> str:
    """One aligned row per kind of pair."""
    return format_table(
        ("pairs", "ordered", "kept", "tied", "reversed", "skipped"),
        [
            (
                row.pairs,
                row.ordered,
                *(f"{v:.0%}" for v in (row.kept, row.tied, row.reversed, row.skipped)),
            )
            for row in rows
        ],
    )


def noise_warnings(rows: Sequence[OrderKept], noise: str) -> list[str]:
    """A warning when the imperfections leave early training little order to learn from."""
    random = next((row for row in rows if row.pairs == "random episodes"), None)
    if random is None or not random.ordered or random.kept >= KEPT_WARNING:
        return []
    return [
        f"under --teacher-noise {noise}, only {random.kept:.0%} of the pairs of random episodes "
        f"that the teacher orders keep that order ({random.tied:.0%} tie, {random.reversed:.0%} "
        f"reverse, {random.skipped:.0%} skipped): the first rounds give the reward model little "
        f"to learn from. For scale: side_press keeps 50% under gauss:0.8, where 3 of 5 seeds "
        f"reached 80% style success with adaptive labels and 5 of 5 with --labels hard "
        f"(benchmarks/README.md)"
    ]
