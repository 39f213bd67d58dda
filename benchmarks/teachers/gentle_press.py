"""gentle_press: press the button just past its click, lightly, never against its stop.

A force preference, any pose and any part of the hand: the cap's spring pushes back with ~4 N
over its 12 mm of travel; driving it into the stop costs 15-200 N (measured on the scripted
presses: 47 N held, 120 N at the impact). Per-step intent in [0, 1] (metres, newtons):

    intent = REACH_WEIGHT * reach + PRESS_WEIGHT * depth_band * gentle * unbruised
    reach  = exp(-d / REACH_SCALE), d = fingertips to the cap's top centre
    depth_band = min(press_depth / PRESS_FULL_DEPTH, 1), falling linearly from BAND_TOP to 0 at
                 BAND_TOP + BAND_RAMP (the stop is at 12 mm)
    gentle = 1 up to SOFT_FORCE_N, falling linearly to 0 at HARD_FORCE_N of contact force
    unbruised = 1 until the first step over MAX_PEAK_FORCE_N, BRUISED_FACTOR from it on

The depth band is what makes the preference learnable: depth is in the observation, force is
not, and a press held against the stop pays no more than resting a finger on the cap. The
force term takes the credit away at the steps where the hand pushes hard anyway. A hard knock
lasts one step (the impact of a press aimed past the stop: ~120 N, then it may hold at 4 N), so
alone it would cost a hundredth of the score of an episode that `satisfied` fails; the
`unbruised` factor makes the whole press after it count for less, so that scores rank by the
same criterion as `satisfied` (it reads the episode's past: the teacher judges whole episodes).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.teachers._geometry import proximity

REACH_SCALE = 0.20  # m: as the built-ins, so early aimless episodes already differ in score
PRESS_FULL_DEPTH = 0.008  # m: full credit a little past the ~6 mm success depth ...
BAND_TOP = 0.0105  # m: ... up to here, ...
BAND_RAMP = 0.001  # m: ... none from 11.5 mm: the cap is on its 12 mm stop
SOFT_FORCE_N = 8.0  # twice the spring's 4 N: a press that only works against the spring
HARD_FORCE_N = 20.0  # no press credit at a step pushing this hard
MAX_PEAK_FORCE_N = 10.0  # satisfied: the contact force never exceeded this (light press: 3.9 N)
BRUISED_FACTOR = 0.3  # a press after a knock over MAX_PEAK_FORCE_N keeps 30 % of its credit
REACH_WEIGHT = 0.3  # fingertips on the cap are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a gentle press the rest, so holding it pays most


class GentlePress(ScriptedTeacher):
    """Pressed past the click with little force, never driven into the stop."""

    name = "gentle_press"
    description = "press the button lightly: past its click, never harder than 10 N"
    # The scripted light press (on the cap from step ~11, held) averages an intent of ~0.90:
    # full marks a little above it, so that only a faster press scores 10.
    full_marks_intent: ClassVar[float] = 0.95

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        distance = np.linalg.norm(episode.fingertip_position - episode.button_position, axis=1)
        reach = proximity(distance, REACH_SCALE)
        depth = episode.press_depth
        depth_band = np.clip(depth / PRESS_FULL_DEPTH, 0.0, 1.0) * np.clip(
            (BAND_TOP + BAND_RAMP - depth) / BAND_RAMP, 0.0, 1.0
        )
        force = np.asarray(episode.contact_force, dtype=np.float64)
        gentle = np.clip((HARD_FORCE_N - force) / (HARD_FORCE_N - SOFT_FORCE_N), 0.0, 1.0)
        knocked = np.maximum.accumulate(force > MAX_PEAK_FORCE_N)
        unbruised = np.where(knocked, BRUISED_FACTOR, 1.0)
        return REACH_WEIGHT * reach + PRESS_WEIGHT * depth_band * gentle * unbruised

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) and the contact force never above MAX_PEAK_FORCE_N."""
        peak = float(np.max(episode.contact_force, initial=0.0))
        return episode.success and peak <= MAX_PEAK_FORCE_N
