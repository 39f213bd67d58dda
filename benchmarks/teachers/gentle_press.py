"""gentle_press: press the button lightly: past its click, never pushing harder than 10 N.

A force preference, any pose and any part of the hand: the cap's spring pushes back with up to
4 N, so any push harder than that takes the cap to its 12 mm stop, and from there the force is
the hand's alone (measured on the scripted presses: 47 N held, ~120 N at the impact of one
aimed past the stop). Per-step intent in [0, 1] (metres, newtons):

    intent = REACH_WEIGHT * reach + PRESS_WEIGHT * press * gentle * unbruised
    reach  = exp(-d / REACH_SCALE), d = fingertips to the cap's top centre
    press  = min(press_depth / PRESS_FULL_DEPTH, 1)
    gentle = 1 up to SOFT_FORCE_N, falling linearly to 0 at HARD_FORCE_N of contact force
    unbruised = 1 until the first step over MAX_PEAK_FORCE_N, BRUISED_FACTOR from it on

The force, not the depth, is the preference: depth says little (a 5 N push holds the cap on its
stop, like a 60 N one), while the force follows the hand's push at the same step, so `gentle` is
paid step by step. A hard knock lasts one step (the impact of a press aimed past the stop), so
alone it would cost a hundredth of the score of an episode that `satisfied` fails; `unbruised`
makes the whole press after it count for less, so that scores rank by the same criterion as
`satisfied` (it reads the episode's past: the teacher judges whole episodes). The `gentle` ramp
is half way down at MAX_PEAK_FORCE_N, the satisfied test's limit.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.teachers._geometry import proximity

REACH_SCALE = 0.20  # m: as the built-ins, so early aimless episodes already differ in score
PRESS_FULL_DEPTH = 0.008  # m: full credit a little past the ~6 mm success depth
SOFT_FORCE_N = 6.0  # full credit up to 1.5x the spring's 4 N ...
HARD_FORCE_N = 14.0  # ... none from here, half at MAX_PEAK_FORCE_N
MAX_PEAK_FORCE_N = 10.0  # satisfied: the contact force never exceeded this (light press: 3.9 N)
BRUISED_FACTOR = 0.3  # a press after a knock over MAX_PEAK_FORCE_N keeps 30 % of its credit
REACH_WEIGHT = 0.3  # fingertips on the cap are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a gentle press the rest, so holding it pays most


class GentlePress(ScriptedTeacher):
    """Pressed past the click, never pushing harder than MAX_PEAK_FORCE_N."""

    name = "gentle_press"
    description = "press the button lightly: past its click, never harder than 10 N"
    # The scripted light press (on the cap from step ~11, held) averages an intent of ~0.90:
    # full marks a little above it, so that only a faster press scores 10.
    full_marks_intent: ClassVar[float] = 0.95

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        distance = np.linalg.norm(episode.fingertip_position - episode.button_position, axis=1)
        reach = proximity(distance, REACH_SCALE)
        press = np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0)
        force = np.asarray(episode.contact_force, dtype=np.float64)
        gentle = np.clip((HARD_FORCE_N - force) / (HARD_FORCE_N - SOFT_FORCE_N), 0.0, 1.0)
        knocked = np.maximum.accumulate(force > MAX_PEAK_FORCE_N)
        unbruised = np.where(knocked, BRUISED_FACTOR, 1.0)
        return REACH_WEIGHT * reach + PRESS_WEIGHT * press * gentle * unbruised

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) and the contact force never above MAX_PEAK_FORCE_N."""
        peak = float(np.max(episode.contact_force, initial=0.0))
        return episode.success and peak <= MAX_PEAK_FORCE_N
