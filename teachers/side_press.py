"""side_press: turn the gripper parallel to the table and press the button with its side.

Per-step intent in [0, 1] (positions in metres, world frame):

    intent  = contact * (REACH_WEIGHT * reach * (POSTURE_FLOOR + (1 - POSTURE_FLOOR) * posture)
                         + PRESS_WEIGHT * press * posture)
    posture = cos^2(angle of the approach axis out of the table plane)
    reach   = exp(-d / REACH_SCALE),  d = distance from the point FINGER_HALF_THICKNESS above
              the cap's top centre to the nearest point of the fingers' centre line (the last
              FINGER_LENGTH before the fingertips, along the approach axis)
    press   = min(press_depth / PRESS_FULL_DEPTH, 1) at steps with a side contact, else 0
    contact = FINGERTIP_CONTACT_FACTOR at steps where the fingertip pads push the cap and no
              other part of the hand touches it, else 1

With the fingers horizontal, their centre line FINGER_HALF_THICKNESS above the cap top means
their underside rests on it. The press pays only for a side contact and only as far as the
gripper is flat, so an agent maximising the summed intent lays its fingers flat on the cap and
pushes down. Any horizontal direction of the approach axis counts: the style is "parallel to
the table", not a heading. The posture floor keeps a gradient toward the cap while the gripper
is still upright, as it is at the start.
"""

from __future__ import annotations

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher
from custom_behaviors.teachers._geometry import (
    angle_from_horizontal,
    closest_point_on_segment,
    proximity,
)

REACH_SCALE = 0.20  # m: reach 0.6 at 10 cm and ~0.2 at the start pose 0.3 m away, so early,
# aimless episodes already get scores that differ by more than the 0.2 equality band
FINGER_LENGTH = 0.04  # m: the length of the Panda fingers that can lie on the cap, from the tips
FINGER_HALF_THICKNESS = 0.01  # m: Panda finger pads are ~18 mm thick across their flat faces
PRESS_FULL_DEPTH = 0.008  # m: full press credit a little past the ~6 mm success depth
REACH_WEIGHT = 0.3  # fingers resting on the cap are worth 0.3 ...
PRESS_WEIGHT = 0.7  # ... a full side press the rest, so holding the press pays most
POSTURE_FLOOR = 0.2  # an upright gripper keeps 20 % of its reach: a gradient toward the cap
FINGERTIP_CONTACT_FACTOR = 0.2  # pushing with the fingertip pads alone keeps 20 %
STYLE_MAX_TILT_DEG = 20.0  # satisfied: the approach axis within 20 degrees of the table plane


class SidePress(ScriptedTeacher):
    """Fingers parallel to the table, their underside pressing the cap."""

    name = "side_press"
    description = "press the button with the side of the fingers, gripper parallel to the table"

    def intent(self, episode: EpisodeRecord) -> np.ndarray:
        """Per-step intent (T,) in [0, 1] (formula in the module docstring)."""
        posture = np.cos(angle_from_horizontal(episode.approach_axis)) ** 2
        tips = episode.fingertip_position
        finger_base = tips - FINGER_LENGTH * episode.approach_axis
        rest_point = episode.button_position + np.array([0.0, 0.0, FINGER_HALF_THICKNESS])
        nearest = closest_point_on_segment(finger_base, tips, rest_point)
        reach = proximity(np.linalg.norm(nearest - rest_point, axis=-1), REACH_SCALE)
        press = np.clip(episode.press_depth / PRESS_FULL_DEPTH, 0.0, 1.0) * episode.side_contact
        wrong_contact = episode.fingertip_contact & ~episode.side_contact
        contact = np.where(wrong_contact, FINGERTIP_CONTACT_FACTOR, 1.0)
        reaching = REACH_WEIGHT * reach * (POSTURE_FLOOR + (1.0 - POSTURE_FLOOR) * posture)
        return contact * (reaching + PRESS_WEIGHT * press * posture)

    def satisfied(self, episode: EpisodeRecord) -> bool:
        """Pressed (success) with a side contact at a step where the approach axis is within
        STYLE_MAX_TILT_DEG of the table plane."""
        flat = angle_from_horizontal(episode.approach_axis) <= np.radians(STYLE_MAX_TILT_DEG)
        return bool(np.any(episode.is_success & episode.side_contact & flat))
