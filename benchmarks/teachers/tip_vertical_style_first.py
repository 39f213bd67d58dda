"""tip_vertical_style_first: tip_vertical, with every episode in its style scored above any that
is not.

tip_vertical's score is its mean per-step intent, so it pays for the time pressed: a press begun
75% into the episode scores 2.86 and a press lifted at once 4.01, both in the style, while a
hover above the cap held all episode scores 3.79 (`custom-behaviors check-teacher tip_vertical`,
"the style does not outscore near misses"). A learning policy's first presses in the style are
late or brief, so under imperfect scores they tie with or lose to hovering. Measured under
`--teacher-noise integer` (seed 0, benchmarks/results/teacher_models): the policy reached 60%
style success at 15k env steps with its evaluation episodes scoring 1.72 on average, then every
round's five scores were a 2 from 16k to 28k env steps, and it fell to 0% by 35k.

This teacher keeps tip_vertical's intent and `satisfied`. It scores an episode in the style
STYLE_FLOOR + (10 - STYLE_FLOOR) s / 10 from tip_vertical's score s: 5 to 10, in tip_vertical's
order among themselves (the late press 6.4, the brief one 7.0, a held press 10). One not in the
style keeps s up to MISS_CEILING: the early progress of reaching and hovering (0-4) is scored as
before, and a near miss that tip_vertical gives a full 10 (a held press tilted 30 degrees) gets
4.5. A person asked how much an episode is their way would score a press in their style above a
hover or a press at the wrong angle too. SAC on its intent (`--reward true`) is tip_vertical's
run.
"""

from __future__ import annotations

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teachers.tip_vertical import TipVertical

STYLE_FLOOR = 5.0  # the lowest score of an episode in the style: above tip_vertical's hover
MISS_CEILING = 4.5  # the highest of one not in it: clear of the floor by twice the 0.2 band


def style_first(score: float, in_style: bool) -> float:
    """tip_vertical's score (0-10) of an episode: the style lifted onto [STYLE_FLOOR, 10], the
    rest capped at MISS_CEILING."""
    if in_style:
        return STYLE_FLOOR + (10.0 - STYLE_FLOOR) * score / 10.0
    return min(score, MISS_CEILING)


class TipVerticalStyleFirst(TipVertical):
    """tip_vertical, its episodes in the style scored 5-10 and the rest at most 4.5."""

    name = "tip_vertical_style_first"
    description = "tip_vertical's style, any episode in it scored 5-10, every miss at most 4.5"

    def score(self, episode: EpisodeRecord) -> float:
        return style_first(super().score(episode), self.satisfied(episode))
