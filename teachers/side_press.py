"""side_press: turn the gripper parallel to the table and press the button with its side.

Per-step intent (all factors in [0, 1]; positions in metres, world frame):

    intent = posture * progress * contact
    posture  = POSTURE_FLOOR + (1 - POSTURE_FLOOR) * cos^2(tilt)
    tilt     = angle of the approach axis out of the table plane
    progress = REACH_WEIGHT * exp(-d / REACH_SCALE)
             + PRESS_WEIGHT * min(press_depth / PRESS_FULL_DEPTH, 1) * [side contact]
    d        = distance from the point FINGER_HALF_THICKNESS above the cap's top centre to the
               nearest point of the fingers' centre line (the last FINGER_LENGTH before the tips)
    contact  = FINGERTIP_CONTACT_FACTOR if the fingertip pads push the cap, else 1

With the fingers horizontal, their centre line FINGER_HALF_THICKNESS above the cap top means
the fingers' underside rests on it. Only a press by the side earns the press term, so the agent
that maximises the summed intent lays the fingers flat on the cap and pushes down.
"""

from __future__ import annotations

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from teachers._geometry import angle_from_horizontal, closest_point_on_segment, proximity

REACH_SCALE = 0.10  # m: proximity 0.37 at 10 cm, ~0.05 from the start pose ~0.3 m away
FINGER_LENGTH = 0.04  # m: the part of the Panda fingers that can lie on the cap, back from the tips
FINGER_HALF_THICKNESS = 0.01  # m: Panda fingers are ~2 cm thick across their flat faces
PRESS_FULL_DEPTH = 0.008  # m: full press credit a little past the ~6 mm success depth
REACH_WEIGHT = 0.3  # resting the fingers on the cap is worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a full side press the rest, so holding the press pays most
POSTURE_FLOOR = 0.2  # a tilted gripper keeps 20 % of its progress: reaching still has a gradient
FINGERTIP_CONTACT_FACTOR = 0.2  # pushing with the fingertip pads keeps 20 % of the intent
STYLE_MAX_TILT_DEG = 20.0  # satisfied: the approach axis within 20 degrees of the table plane


class SidePress(ScriptedTeacher):
    """Fingers parallel to the table, their underside pressing the cap."""

    name = "side_press"
    description = "press the button with the side of the fingers, gripper parallel to the table"

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        horizontality = np.cos(angle_from_horizontal(episode.approach_axis)) ** 2
        posture = POSTURE_FLOOR + (1.0 - POSTURE_FLOOR) * horizontality
        tips = episode.fingertip_position
        finger_base = tips - FINGER_LENGTH * episode.approach_axis
        rest_point = episode.button_position + np.array([0.0, 0.0, FINGER_HALF_THICKNESS])
        nearest = closest_point_on_segment(finger_base, tips, rest_point)
        reach = proximity(np.linalg.norm(nearest - rest_point, axis=-1), REACH_SCALE)
        press = np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0) * episode.side_contact
        progress = REACH_WEIGHT * reach + PRESS_WEIGHT * press
        contact = np.where(episode.fingertip_contact, FINGERTIP_CONTACT_FACTOR, 1.0)
        return posture * progress * contact

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) with a side contact at a step where the approach axis is within
        STYLE_MAX_TILT_DEG of the table plane."""
        flat = angle_from_horizontal(episode.approach_axis) <= np.radians(STYLE_MAX_TILT_DEG)
        return bool(np.any(episode.is_success & episode.side_contact & flat))
