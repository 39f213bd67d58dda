"""Synthetic EpisodeRecords with plausible geometry, for teacher tests that need no simulator.

The world, as the env builds it: the Panda's base at the origin on a table at z = 0 (metres,
world frame, z up, +x away from the robot); a button whose cap top is ~5.5 cm above the table
at x in [0.45, 0.65], y in [-0.15, 0.15]. The gripper tilts in the x-z plane from pointing down,
approach axis (0, 0, -1), to lying flat with the approach axis +x; the finger opening axis stays
along world y. The fingertips are 1 cm beyond the tool centre point along the approach axis.

Three scripted kinds: a tip press (vertical, fingertips pressed on the cap), a side press
(horizontal, the fingers' underside pressed on the cap), and a random wander around the start.
The press begins at `press_step` and is held to the end. The contact geometry (fingertip frame)
is what the booleans say: on the pads' ends for a fingertip contact, on the fingers' underside
2 cm back for a side contact.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from custom_behaviors.episode import EpisodeRecord

STEPS = 100  # control steps per episode, as in the env
CAP_HEIGHT = 0.055  # m: the cap top above the table
CAP_RADIUS = 0.02  # m: contact only within this lateral distance of the cap centre
TRAVEL = 0.012  # m: the cap's prismatic travel
SUCCESS_DEPTH = 0.006  # m: pressed past this is success
PRESS_DEPTH = 0.010  # m: how deep the scripted presses push (within the travel)
TIP_BEYOND_TCP = 0.01  # m: fingertips past the tool centre point along the approach axis
FINGER_HALF_THICKNESS = 0.01  # m: finger centre line above its underside when lying flat
SIDE_CONTACT_BACK = 0.02  # m: the cap sits this far back from the tips under the flat fingers
HOVER = 0.08  # m: the scripted approach pauses this high above the cap before descending
DESCENT_STEPS = 12  # steps from the hover point down to the cap
PRESS_RAMP_STEPS = 3  # steps to push the cap from contact to PRESS_DEPTH
PRESS_FORCE = 40.0  # N: about what the scripted presses in the env hold at the cap's stop
LINKS = ("panda_leftfinger", "panda_rightfinger")
START_TIP = np.array([0.35, 0.0, 0.40])  # m: fingertips at the start pose, gripper vertical
# Panda arm joint angles (radians) of a ready pose; teachers do not read joint angles, so the
# synthetic records carry this constant rather than angles matching the fingertip path.
READY_JOINTS = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def random_button(rng: np.random.Generator) -> np.ndarray:
    """A cap-top position (3,) in metres, world frame, where the task samples buttons."""
    return np.array([rng.uniform(0.45, 0.65), rng.uniform(-0.15, 0.15), CAP_HEIGHT])


def approach_from_tilt(tilt: np.ndarray) -> np.ndarray:
    """Approach axes (T, 3) for tilts (T,) in radians: 0 points down, pi/2 points +x."""
    return np.stack([np.sin(tilt), np.zeros_like(tilt), -np.cos(tilt)], axis=-1)


def _smoothstep(steps: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, steps)
    return s * s * (3.0 - 2.0 * s)


def _path(waypoints: list[np.ndarray], counts: list[int]) -> np.ndarray:
    """Points (sum(counts), 3): smoothstep segments between successive waypoints."""
    legs = [
        a + _smoothstep(n)[:, None] * (b - a)
        for a, b, n in zip(waypoints, waypoints[1:], counts, strict=False)
    ]
    return np.concatenate(legs, axis=0)


def _record(
    tips: np.ndarray,
    tilt: np.ndarray,
    button: np.ndarray,
    press_depth: np.ndarray,
    fingertip_contact: np.ndarray,
    side_contact: np.ndarray,
) -> EpisodeRecord:
    """An EpisodeRecord from fingertip positions (T, 3), tilts (T,) and the cap's state."""
    steps = len(tips)
    approach = approach_from_tilt(tilt)
    y_axis = np.tile([0.0, 1.0, 0.0], (steps, 1))
    x_axis = np.cross(y_axis, approach)  # right-handed gripper frame: x = y cross z
    tcp = tips - TIP_BEYOND_TCP * approach
    buttons = np.tile(button, (steps, 1))
    previous = np.vstack([tcp[:1], tcp[:-1]])
    previous_tilt = np.concatenate([tilt[:1], tilt[:-1]])
    actions = np.clip(
        np.column_stack([(tcp - previous) / 0.05, (tilt - previous_tilt) / np.radians(10.0)]), -1, 1
    )
    observations = np.column_stack([tcp, approach, buttons, press_depth])
    contact = fingertip_contact | side_contact
    extra: dict[str, Any] = {}
    if "joint_positions" in {field.name for field in fields(EpisodeRecord)}:
        extra["joint_positions"] = np.tile(READY_JOINTS, (steps, 1))
    # Contact geometry in the fingertip frame (custom_behaviors.contact): the cap's top pushes
    # straight up, on the pads' ends for a fingertip contact, on the fingers' underside
    # SIDE_CONTACT_BACK behind the tips for a side contact alone.
    up = np.column_stack([x_axis[:, 2], y_axis[:, 2], approach[:, 2]])
    side_only = (side_contact & ~fingertip_contact)[:, None]
    underside = np.array([FINGER_HALF_THICKNESS, 0.0, -SIDE_CONTACT_BACK])
    extra["contact_point"] = np.where(side_only, underside, 0.0) * contact[:, None]
    extra["contact_normal"] = np.where(contact[:, None], up, 0.0)
    extra["contact_force"] = np.where(contact, PRESS_FORCE, 0.0)
    return EpisodeRecord(
        observations=observations.astype(np.float32),
        actions=actions.astype(np.float32),
        ee_position=tcp,
        fingertip_position=tips,
        approach_axis=approach,
        gripper_x_axis=x_axis,
        gripper_y_axis=y_axis,
        button_position=buttons,
        press_depth=press_depth,
        fingertip_contact=fingertip_contact,
        side_contact=side_contact,
        is_success=press_depth > SUCCESS_DEPTH,
        touching_links=tuple(LINKS if touching else () for touching in contact),
        **extra,
    )


def _press_profile(press_step: int, steps: int) -> np.ndarray:
    """Press depth (steps - press_step,) in metres: ramp to PRESS_DEPTH, then held."""
    ramp = np.minimum(np.arange(1, steps - press_step + 1) / PRESS_RAMP_STEPS, 1.0)
    return PRESS_DEPTH * ramp


def tip_press_episode(
    rng: np.random.Generator, press_step: int = 35, tilt_deg: float = 3.0, steps: int = STEPS
) -> EpisodeRecord:
    """Gripper vertical (tilted `tilt_deg` toward +x), fingertips over the cap, down, pressed."""
    button = random_button(rng)
    start = START_TIP + rng.normal(0.0, 0.02, 3)
    hover_step = press_step - DESCENT_STEPS
    tips = _path([start, button + [0, 0, HOVER], button], [hover_step, DESCENT_STEPS])
    depth_after = _press_profile(press_step, steps)
    tips = np.vstack([tips, button - np.outer(depth_after, [0, 0, 1])])
    tips[press_step:, :2] += rng.normal(0.0, 0.0005, (steps - press_step, 2))  # hand tremor
    tilt = np.full(steps, np.radians(tilt_deg)) + rng.normal(0.0, np.radians(1.0), steps)
    depth = np.concatenate([np.zeros(press_step), depth_after])
    on_cap = np.arange(steps) >= press_step
    return _record(
        tips, tilt, button, depth, fingertip_contact=on_cap, side_contact=np.zeros(steps, bool)
    )


def side_press_episode(
    rng: np.random.Generator, press_step: int = 35, tilt_deg: float = 3.0, steps: int = STEPS
) -> EpisodeRecord:
    """Gripper turned flat (`tilt_deg` short of horizontal) on the way, fingers' underside
    lowered onto the cap and pressed."""
    button = random_button(rng)
    hover_step = press_step - DESCENT_STEPS
    tilt = np.concatenate(
        [
            np.radians(90.0 - tilt_deg) * _smoothstep(hover_step),
            np.full(steps - hover_step, np.radians(90.0 - tilt_deg)),
        ]
    ) + rng.normal(0.0, np.radians(1.0), steps)
    approach = approach_from_tilt(tilt)
    # Track the point of the fingers' centre line that ends up over the cap.
    rest = button + [0, 0, FINGER_HALF_THICKNESS]
    start = START_TIP + rng.normal(0.0, 0.02, 3) - SIDE_CONTACT_BACK * approach[0]
    contact_point = _path([start, rest + [0, 0, HOVER], rest], [hover_step, DESCENT_STEPS])
    depth_after = _press_profile(press_step, steps)
    contact_point = np.vstack([contact_point, rest - np.outer(depth_after, [0, 0, 1])])
    tips = contact_point + SIDE_CONTACT_BACK * approach
    depth = np.concatenate([np.zeros(press_step), depth_after])
    on_cap = np.arange(steps) >= press_step
    return _record(
        tips, tilt, button, depth, fingertip_contact=np.zeros(steps, bool), side_contact=on_cap
    )


def random_wander_episode(rng: np.random.Generator, steps: int = STEPS) -> EpisodeRecord:
    """Random actions around the start pose: smoothed random velocity and tilt, no contact.

    The fingertips stay above 12 cm, well clear of the cap (top at 5.5 cm)."""
    button = random_button(rng)
    velocity = np.zeros(3)
    tips = np.empty((steps, 3))
    position = START_TIP + rng.normal(0.0, 0.02, 3)
    low, high = np.array([0.25, -0.3, 0.12]), np.array([0.7, 0.3, 0.5])
    for t in range(steps):
        velocity = 0.8 * velocity + rng.uniform(-1.0, 1.0, 3) * 0.01  # m per step
        position = np.clip(position + velocity, low, high)
        tips[t] = position
    tilt = np.clip(np.cumsum(rng.uniform(-1.0, 1.0, steps) * np.radians(8.0)), 0.0, np.pi / 2)
    none = np.zeros(steps, bool)
    return _record(tips, tilt, button, np.zeros(steps), fingertip_contact=none, side_contact=none)


def hold_pose_episode(
    fingertips: np.ndarray, tilt_deg: float, button: np.ndarray, steps: int = STEPS
) -> EpisodeRecord:
    """The gripper held still, fingertips at `fingertips` (3,), clear of the cap (no contact)."""
    none = np.zeros(steps, bool)
    tips = np.tile(np.asarray(fingertips, dtype=np.float64), (steps, 1))
    tilt = np.full(steps, np.radians(tilt_deg))
    return _record(tips, tilt, np.asarray(button, dtype=np.float64), np.zeros(steps), none, none)
