"""tip_vertical_wide: tip_vertical's style, intent and `satisfied`, scored on a wider scale.

Session 11 traced tip_vertical's failures under `--teacher-noise gauss:0.8` to its scale
(benchmarks/README.md, "Why tip_vertical fails under noise"): its score is the mean intent over
the episode, so a brief upright press, which satisfies it, scores ~2-3 and a reach ~1-2, and a
learning policy's first 50 scores spread by SD 0.66-0.89, no more than the noise's 0.89. A
person would more likely give such a press a 6 or 7.

This teacher keeps every part of tip_vertical but `full_marks_intent`: 0.25 instead of 0.65,
so each score is tip_vertical's times 2.6, clipped at 10. SAC on its intent (`--reward true`)
is the same run as on tip_vertical's. Under the same noise, the signal is 2.6 times larger,
and held presses all score 10 (they saturate). Learning from its scores with and without noise
separates the teacher's scale from the method as the cause.
"""

from __future__ import annotations

from custom_behaviors.teachers.tip_vertical import TipVertical


class TipVerticalWide(TipVertical):
    """tip_vertical with a mean intent of 0.25 worth a full 10 (tip_vertical: 0.65)."""

    name = "tip_vertical_wide"
    description = "tip_vertical's style, its scores 2.6 times as spread (clipped at 10)"
    full_marks_intent = 0.25
