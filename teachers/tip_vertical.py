"""tip_vertical: press the button with the fingertips, the gripper pointing straight down.

Per-step intent in [0, 1] (positions in metres, world frame):

    intent  = contact * (REACH_WEIGHT * reach * (POSTURE_FLOOR + (1 - POSTURE_FLOOR) * posture)
                         + PRESS_WEIGHT * press * posture)
    posture = cos^2(angle of the approach axis from world down), 0 past horizontal
    reach   = exp(-d / REACH_SCALE),  d = sqrt((LATERAL_WEIGHT * lateral)^2 + height^2),
              lateral and height of the fingertips from the cap's top centre
    press   = min(press_depth / PRESS_FULL_DEPTH, 1) at steps with a fingertip contact, else 0
    contact = SIDE_CONTACT_FACTOR at steps where the side of the hand touches the cap and the
              fingertips do not, else 1

Weighing the lateral offset more than the height makes "over the cap first, then down" the
steepest way in: the fingertips approach from above. The press pays only for the fingertips and
only as far as the gripper is vertical, so an agent maximising the summed intent presses with
its tips, pointing down, and holds the press. The posture floor keeps a gradient toward the cap
for a tilted gripper.
"""

from __future__ import annotations

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.teachers._geometry import (
    angle_from_vertical,
    height_above,
    lateral_distance,
    proximity,
)

REACH_SCALE = 0.20  # m: reach 0.6 at 10 cm and ~0.2 at the start pose 0.3 m away, so early,
# aimless episodes already get scores that differ by more than the 0.2 equality band
LATERAL_WEIGHT = 2.0  # a lateral miss counts double: centre over the cap, then descend
PRESS_FULL_DEPTH = 0.008  # m: full press credit a little past the ~6 mm success depth
REACH_WEIGHT = 0.3  # fingertips resting on the cap are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a full fingertip press the rest, so holding the press pays most
POSTURE_FLOOR = 0.2  # a horizontal gripper keeps 20 % of its reach: a gradient toward the cap
SIDE_CONTACT_FACTOR = 0.2  # touching the cap with the side, not the tips, keeps 20 %
STYLE_MAX_TILT_DEG = 20.0  # satisfied: the gripper within 20 degrees of vertical while pressed


class TipVertical(ScriptedTeacher):
    """Fingertips on the cap, gripper vertical, pressed from above."""

    name = "tip_vertical"
    description = "press the button with the fingertips, gripper pointing straight down"

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        posture = np.clip(np.cos(angle_from_vertical(episode.approach_axis)), 0.0, 1.0) ** 2
        lateral = lateral_distance(episode.fingertip_position, episode.button_position)
        height = height_above(episode.fingertip_position, episode.button_position)
        reach = proximity(np.hypot(LATERAL_WEIGHT * lateral, height), REACH_SCALE)
        press = (
            np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0) * episode.fingertip_contact
        )
        wrong_contact = episode.side_contact & ~episode.fingertip_contact
        contact = np.where(wrong_contact, SIDE_CONTACT_FACTOR, 1.0)
        reaching = REACH_WEIGHT * reach * (POSTURE_FLOOR + (1.0 - POSTURE_FLOOR) * posture)
        return contact * (reaching + PRESS_WEIGHT * press * posture)

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) with a fingertip contact at a step where the gripper is within
        STYLE_MAX_TILT_DEG of vertical."""
        upright = angle_from_vertical(episode.approach_axis) <= np.radians(STYLE_MAX_TILT_DEG)
        return bool(np.any(episode.is_success & episode.fingertip_contact & upright))
