"""tip_vertical: press the button with the fingertips, the gripper pointing straight down.

Per-step intent (all factors in [0, 1]; positions in metres, world frame):

    intent = posture * progress * contact
    posture  = POSTURE_FLOOR + (1 - POSTURE_FLOOR) * cos^2(tilt)
    tilt     = angle of the approach axis from world down (0, 0, -1)
    progress = REACH_WEIGHT * exp(-d / REACH_SCALE)
             + PRESS_WEIGHT * min(press_depth / PRESS_FULL_DEPTH, 1) * [fingertip contact]
    d        = sqrt((LATERAL_WEIGHT * lateral)^2 + height^2), fingertips to the cap's top centre
    contact  = SIDE_CONTACT_FACTOR if another part of the hand touches the cap, else 1

Weighing the lateral offset more than the height makes "over the cap first, then down" the
steepest way in: the fingertips approach from above. Only a press by the fingertips earns the
press term, so the agent that maximises the summed intent presses vertically with its tips.
"""

from __future__ import annotations

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from teachers._geometry import angle_from_vertical, height_above, lateral_distance, proximity

REACH_SCALE = 0.10  # m: proximity 0.37 at 10 cm, ~0.05 from the start pose ~0.3 m away
LATERAL_WEIGHT = 2.0  # a lateral miss counts double: centre over the cap, then descend
PRESS_FULL_DEPTH = 0.008  # m: full press credit a little past the ~6 mm success depth
REACH_WEIGHT = 0.3  # hovering at the cap is worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a full fingertip press the rest, so holding the press pays most
POSTURE_FLOOR = 0.2  # a tilted gripper keeps 20 % of its progress: reaching still has a gradient
SIDE_CONTACT_FACTOR = 0.2  # touching the cap with the side of the hand keeps 20 % of the intent
STYLE_MAX_TILT_DEG = 20.0  # satisfied: the gripper within 20 degrees of vertical while pressed


class TipVertical(ScriptedTeacher):
    """Fingertips on the cap, gripper vertical, pressed from above."""

    name = "tip_vertical"
    description = "press the button with the fingertips, gripper pointing straight down"

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        verticality = np.clip(np.cos(angle_from_vertical(episode.approach_axis)), 0.0, 1.0) ** 2
        posture = POSTURE_FLOOR + (1.0 - POSTURE_FLOOR) * verticality
        lateral = lateral_distance(episode.fingertip_position, episode.button_position)
        height = height_above(episode.fingertip_position, episode.button_position)
        reach = proximity(np.hypot(LATERAL_WEIGHT * lateral, height), REACH_SCALE)
        press = np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0) * episode.fingertip_contact
        progress = REACH_WEIGHT * reach + PRESS_WEIGHT * press
        contact = np.where(episode.side_contact, SIDE_CONTACT_FACTOR, 1.0)
        return posture * progress * contact

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) with a fingertip contact at a step where the gripper is within
        STYLE_MAX_TILT_DEG of vertical."""
        upright = angle_from_vertical(episode.approach_axis) <= np.radians(STYLE_MAX_TILT_DEG)
        return bool(np.any(episode.is_success & episode.fingertip_contact & upright))
