"""gentle_press: press the button lightly: hold it past its click with under 10 N of force.

A force preference, any pose and any part of the hand: the cap's spring pushes back with up to
4 N, so any push harder than that takes the cap to its 12 mm stop, and from there the force is
the hand's alone (measured on the scripted presses, as each step's mean: 47 N held, 193 N by one
aimed further past the stop). A light press holds the cap between its click and its stop. Per-step
intent in [0, 1] (metres, newtons):

    intent = REACH_WEIGHT * reach + PRESS_WEIGHT * press * gentle
    reach  = exp(-d / REACH_SCALE), d = fingertips to the cap's top centre
    press  = min(press_depth / PRESS_FULL_DEPTH, 1)
    gentle = 1 up to SOFT_FORCE_N, falling linearly to 0 at HARD_FORCE_N of contact force

The force, not the depth, is the preference: depth says little (a 5 N push holds the cap on its
stop, like a 60 N one), while the force follows the hand's push at the same step, so `gentle` is
paid step by step and the intent is a function of each step alone, which SAC can maximise.
An earlier version also discounted the whole press after one step over 10 N (the impact of a
fast touch-down); that depends on the episode's past, which no state shows, and SAC on that
intent did not learn to avoid the knock in 40k steps (benchmarks/README.md). So the style is
the hold: `satisfied` asks for a long light hold, not for a flawless first touch. The `gentle`
ramp is half way down at MAX_HOLD_FORCE_N, the satisfied test's limit.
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
HARD_FORCE_N = 14.0  # ... none from here, half at MAX_HOLD_FORCE_N
MAX_HOLD_FORCE_N = 10.0  # satisfied: a light press's steps push under this (light press: 3.9 N)
LIGHT_HOLD_STEPS = 30  # satisfied: at least this many pressed steps that light ...
LIGHT_HOLD_SHARE = 0.8  # ... and this share of all pressed steps (a touch-down knock is allowed)
REACH_WEIGHT = 0.3  # fingertips on the cap are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a gentle press the rest, so holding it pays most


class GentlePress(ScriptedTeacher):
    """Held pressed past the click, pushing under MAX_HOLD_FORCE_N."""

    name = "gentle_press"
    description = "press the button lightly: hold it past its click with under 10 N"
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
        return REACH_WEIGHT * reach + PRESS_WEIGHT * press * gentle

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """At least LIGHT_HOLD_STEPS pressed steps under MAX_HOLD_FORCE_N, and those at least
        LIGHT_HOLD_SHARE of the pressed steps."""
        pressed = np.asarray(episode.is_success, dtype=bool)
        light = pressed & (np.asarray(episode.contact_force) <= MAX_HOLD_FORCE_N)
        count = int(light.sum())
        return count >= LIGHT_HOLD_STEPS and count >= LIGHT_HOLD_SHARE * int(pressed.sum())
