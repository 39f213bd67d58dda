"""tilted_tip_60: press the button with the fingertips, the gripper tilted 60 degrees from down.

A pose between the built-in styles, nearer side_press's flat hand than tip_vertical's upright
one, and pressed with the pads' ends, not the fingers' side. `TiltedTip` is the style at any
target tilt (`tilted_tip_30.py` uses it at 30 degrees). Per-step intent in [0, 1] (positions in
metres, world frame; TARGET_TILT_DEG is the class's `target_tilt_deg`):

    intent  = REACH_WEIGHT * reach * (POSTURE_FLOOR + (1 - POSTURE_FLOOR) * posture)
              + PRESS_WEIGHT * press * posture
    posture = PEAK_SHARE * exp(-((tilt - TARGET_TILT_DEG) / TILT_SCALE_DEG)^2)
              + (1 - PEAK_SHARE) * max(1 - |tilt - TARGET_TILT_DEG| / TARGET_TILT_DEG, 0),
              tilt = the approach axis's angle from world down
    reach   = exp(-d / REACH_SCALE), d = fingertips to the cap's top centre
    press   = min(press_depth / PRESS_FULL_DEPTH, 1) * on_fingertips

The press is judged by where the cap pushes (`on_fingertips`, the contact point within ~5 mm of
the pads' ends), not by `fingertip_contact`: that asks for a contact normal within 45 degrees of
the approach axis, and a tip press tilted 60 degrees reads as a side contact. The posture's
linear part slopes all the way from the upright start pose to the target, so tilting pays a
little from the first degree; its peak makes 45 and 75 degrees clear near misses of 60 (and 15
and 45 of 30). The posture
floor keeps a gradient toward the cap at any tilt; tilting is worth most once pressing.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

import numpy as np

from custom_behaviors.contact import on_fingertips
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.teachers._geometry import angle_from_vertical, proximity

TILT_SCALE_DEG = 15.0  # the peak falls to 0.37 this far from the target ...
PEAK_SHARE = 0.7  # ... so posture is ~0.48 at 15 degrees off it (60's near misses: 45 and 75)
STYLE_TILT_TOLERANCE_DEG = 10.0  # satisfied: within this of the target while pressed
REACH_SCALE = 0.20  # m: as the built-ins, so early aimless episodes already differ in score
PRESS_FULL_DEPTH = 0.008  # m: full press credit a little past the ~6 mm success depth
REACH_WEIGHT = 0.3  # fingertips on the cap at the right tilt are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a full press the rest, so holding the press pays most
POSTURE_FLOOR = 0.5  # an upright gripper keeps half its reach: early episodes' scores differ
ON_TIPS = 0.5  # satisfied: on_fingertips above this (contact centre within ~7.5 mm of the ends)
STYLE_HOLD_STEPS = 5  # satisfied: that many steps pressed so; a press tilting past 60 on its
# way to 75 touches down at 60-70 degrees for 1-2 steps (measured), which is not the style


def tilt_deg(episode: EpisodeRecord) -> np.ndarray:
    """(T,) degrees between the approach axis and world down."""
    return np.degrees(angle_from_vertical(episode.approach_axis))


class TiltedTip(ScriptedTeacher):
    """Fingertip pads on the cap, gripper tilted `target_tilt_deg` from vertical (a subclass
    names the style and sets the tilt)."""

    @property
    @abstractmethod
    def target_tilt_deg(self) -> float:
        """The style's tilt of the approach axis from pointing straight down, degrees: a class
        attribute of each subclass (abstract here, so this base is no teacher of its own)."""

    # The scripted tilt-60 press (on the cap from step ~11, held) averages an intent of ~0.88:
    # full marks a little above it, so that only a faster press scores 10 and near misses
    # stay ranked below (the default 0.65 would give every press at ~60 degrees a full 10).
    full_marks_intent: ClassVar[float] = 0.95

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        off = tilt_deg(episode) - self.target_tilt_deg
        peak = np.exp(-((off / TILT_SCALE_DEG) ** 2))
        slope = np.clip(1.0 - np.abs(off) / self.target_tilt_deg, 0.0, 1.0)
        posture = PEAK_SHARE * peak + (1.0 - PEAK_SHARE) * slope
        distance = np.linalg.norm(episode.fingertip_position - episode.button_position, axis=1)
        reach = proximity(distance, REACH_SCALE)
        press = np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0) * on_fingertips(episode)
        reaching = REACH_WEIGHT * reach * (POSTURE_FLOOR + (1.0 - POSTURE_FLOOR) * posture)
        return reaching + PRESS_WEIGHT * press * posture

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) on the fingertips, the tilt within STYLE_TILT_TOLERANCE_DEG of
        `target_tilt_deg`, for at least STYLE_HOLD_STEPS steps."""
        tilted = np.abs(tilt_deg(episode) - self.target_tilt_deg) <= STYLE_TILT_TOLERANCE_DEG
        on_tips = on_fingertips(episode) > ON_TIPS
        return int(np.sum(episode.is_success & on_tips & tilted)) >= STYLE_HOLD_STEPS


class TiltedTip60(TiltedTip):
    """Fingertip pads on the cap, gripper tilted 60 degrees from vertical."""

    name = "tilted_tip_60"
    description = "press the button with the fingertips, gripper tilted 60 degrees from down"
    target_tilt_deg = 60.0
