"""tip_vertical_wide: tip_vertical's style, intent and `satisfied`, scored on a wider low end.

Session 11 traced tip_vertical's failures under `--teacher-noise gauss:0.8` to its scale
(benchmarks/README.md, "Why tip_vertical fails under noise"): its score is the mean intent over
the episode, so a brief upright press, which satisfies it, scores ~2-3 and a reach ~1-2, and a
learning policy's first 50 scores spread by SD 0.66-0.89, no more than the noise's 0.89. A
person would more likely give such a press a 6 or 7.

This teacher scores tip_vertical's score s as 10 ln(1 + K s / 10) / ln(1 + K), K = 20: a strictly
increasing map of 0 to 0 and 10 to 10, so it orders every pair of episodes as tip_vertical does
(the clean ranking is the same) but spreads the low end, where early policies live, about 2.2
times at s = 1 (1 -> 3.6, 2 -> 5.3, 3 -> 6.4, a hover over the cap 3.8 -> 7.1). A linear
stretch clipped at 10 was tried first and dropped unrun: it scored that hover 9.85 against a
held press's 10, inside the labels' equality band, so it would have taught hovering. Learning
from its scores with and without noise separates the teacher's scale from the method as the
cause; SAC on its intent (`--reward true`) is tip_vertical's run.
"""

from __future__ import annotations

import math

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teachers.tip_vertical import TipVertical

SPREAD = 20.0  # K: how much of the scale the low end gets (K -> 0 is tip_vertical itself)


def widen(score: float) -> float:
    """tip_vertical's score (0-10) on the wide scale (0-10), in the same order."""
    return 10.0 * math.log1p(SPREAD * score / 10.0) / math.log1p(SPREAD)


class TipVerticalWide(TipVertical):
    """tip_vertical, its score through `widen`."""

    name = "tip_vertical_wide"
    description = "tip_vertical's style, its low scores spread (10 ln(1 + 2 s) / ln 21)"

    def score(self, episode: EpisodeRecord) -> float:
        return widen(super().score(episode))
