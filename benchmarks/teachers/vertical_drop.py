"""vertical_drop: come down onto the button along a vertical line, from straight above it.

A path preference, any pose and any part of the hand: near the cap's height, the fingertips
must already be over it. Below COLUMN_HEIGHT above the cap's top they stay within COLUMN_RADIUS
of its vertical axis until the press; a diagonal approach, straight from the start pose, enters
that zone from the side. Per-step intent in [0, 1] (metres, world frame):

    intent = gate * (REACH_WEIGHT * reach + PRESS_WEIGHT * press * on_path)
    reach  = exp(-d / REACH_SCALE), d = sqrt((LATERAL_WEIGHT * lateral)^2 + height^2), the
             fingertips' lateral offset and height from the cap's top centre
    press  = min(press_depth / PRESS_FULL_DEPTH, 1)
    on_path = 1 while the fingertips have not been in the keep-out zone (`keep_out`) before the
             press, OFF_PATH_FACTOR from their first step there on
    gate   = 1 - (1 - ZONE_FACTOR) * below * outside, the soft "inside the keep-out zone":
             below   = clip((COLUMN_HEIGHT + RAMP / 2 - height) / RAMP, 0, 1)
             outside = clip((lateral - COLUMN_RADIUS + RAMP / 2) / RAMP, 0, 1)

Counting the lateral offset double makes "over the cap, then down" the steepest
way in, and the gate makes each step spent low beside the cap worth a tenth: the path is paid
step by step, so an agent maximising the summed intent learns it (the state shows where the
fingertips are). The gate is 0.5 way into its ramps at the satisfied test's edges. At 3 cm a
step, a straight line from the start pose crosses the zone in 1-2 steps of 100, so the gate alone
would leave such a press scoring like the style (measured: 9.5 against 9.4) though `satisfied`
fails it; `on_path` makes the whole press after a way in from the side count for less, so the
scores rank by the same criterion as `satisfied` (it reads the episode's past: the teacher judges
whole episodes).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.teachers._geometry import height_above, lateral_distance, proximity

COLUMN_HEIGHT = 0.05  # m above the cap's top: below it the fingertips must be over the cap
COLUMN_RADIUS = 0.022  # m from the cap's axis, 3 mm inside its rim; measured below 5 cm before
# the press: the scripted presses 3-15 mm off it (a flat hand's fingertips 12-21 mm), a straight
# line from the start pose 25-33 mm
RAMP = 0.01  # m: the gate's soft edges
ZONE_FACTOR = 0.1  # a step in the keep-out zone keeps a tenth of its intent
OFF_PATH_FACTOR = 0.5  # a press after a way in through the zone keeps half its credit (at 0.3,
# SAC on the true intent hovered just above the zone for 30k steps: the risk outweighed the press)
REACH_SCALE = 0.20  # m: as the built-ins, so early aimless episodes already differ in score
LATERAL_WEIGHT = 2.0  # a lateral miss counts double: over the cap first, then down
PRESS_FULL_DEPTH = 0.008  # m: full press credit a little past the ~6 mm success depth
REACH_WEIGHT = 0.3  # fingertips on the cap are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a full press the rest, so holding the press pays most


def keep_out(episode: EpisodeRecord) -> np.ndarray:
    """(T,) bool: the fingertips are low beside the cap (below COLUMN_HEIGHT, off its axis by
    more than COLUMN_RADIUS): where a vertical drop never goes."""
    lateral = lateral_distance(episode.fingertip_position, episode.button_position)
    height = height_above(episode.fingertip_position, episode.button_position)
    return (height < COLUMN_HEIGHT) & (lateral > COLUMN_RADIUS)


class VerticalDrop(ScriptedTeacher):
    """Over the cap first, then straight down onto it; pose and contact are free."""

    name = "vertical_drop"
    description = "press the button coming straight down onto it from above, any pose"
    # The scripted presses (on the cap from step ~11, held) average an intent of ~0.88: full
    # marks a little above it, so that only a faster drop scores 10 (the default 0.65 would give
    # every press a full 10, and the scores would stop ranking).
    full_marks_intent: ClassVar[float] = 0.95

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        lateral = lateral_distance(episode.fingertip_position, episode.button_position)
        height = height_above(episode.fingertip_position, episode.button_position)
        reach = proximity(np.hypot(LATERAL_WEIGHT * lateral, height), REACH_SCALE)
        press = np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0)
        before_press = np.cumsum(episode.is_success) == 0
        strayed = np.maximum.accumulate(keep_out(episode) & before_press)
        on_path = np.where(strayed, OFF_PATH_FACTOR, 1.0)
        below = np.clip((COLUMN_HEIGHT + RAMP / 2 - height) / RAMP, 0.0, 1.0)
        outside = np.clip((lateral - COLUMN_RADIUS + RAMP / 2) / RAMP, 0.0, 1.0)
        gate = 1.0 - (1.0 - ZONE_FACTOR) * below * outside
        return gate * (REACH_WEIGHT * reach + PRESS_WEIGHT * press * on_path)

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success), and never in the keep-out zone before the first pressed step."""
        pressed = np.flatnonzero(episode.is_success)
        return bool(pressed.size) and not np.any(keep_out(episode)[: pressed[0]])
