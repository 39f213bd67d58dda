"""Contact between the robot's hand and the task's target: the geometry a teacher sees.

A robot reports its contacts with the target once per step (`summarize_contacts` turns the
simulator's contact points into that report). The geometry is in the **fingertip frame**: the
gripper's axes (x across the fingers' flat faces, y along the fingers' opening direction, z the
approach axis, from the hand toward the fingertips) with its origin at the fingertips (the
midpoint of the two fingertip pads' ends, the record's `fingertip_position`). So a contact on
the pads' ends has z ~ 0, and -z is how far back from the fingertips, toward the hand, it is.

- `contact_point`: the force-weighted mean of the contact points, metres, fingertip frame;
- `contact_normal`: the force-weighted mean direction in which the target pushes on the hand,
  unit, fingertip frame: (0, 0, -1) pushes straight back along the fingers (a press with the
  tips), (+-1, 0, 0) pushes on the fingers' flat faces (a press with their side);
- `contact_force`: the sum of the contact points' normal forces, newtons, as the mean over the
  control step's physics substeps (`Simulation.step_load`): the load the step carried, not one
  substep's sample, which a stiff contact makes chatter (a learned press held at the cap's stop
  read 0 N at the last substep on half its pressed steps, and over 100 N in the substeps
  before).

The point and the normal are the last substep's (where the contact is at the step's end). At a
step without contact they are zeros (never NaN), and so is the force unless the contact broke
during the step; at a step with contact the normal is a unit vector, while the force may be 0
for a touch without load. Each point weighs its normal force plus WEIGHT_FLOOR_N, so a patch
that touches without load still has a place and a direction.

The two booleans are derived from the same points:

- `fingertip_contact`: a finger link touches and the force-weighted mean normal of the finger
  links' points lies within FINGERTIP_MAX_NORMAL_ANGLE_DEG of the reversed approach axis (when
  only the fingers touch, as in every scripted press, that is `normal_angle_deg(episode) <
  FINGERTIP_MAX_NORMAL_ANGLE_DEG`). It suits a vertical style: pressing a flat cap top, the
  normal's angle equals the gripper's tilt, so past 45 degrees of tilt even a press with the
  tips reads as a side contact. A tilted style should read `on_fingertips` instead.
- `side_contact`: something touches and it is not a fingertip contact, or a link other than the
  fingers (the hand) touches too.

The functions below read these fields from an `EpisodeRecord`, per step, vectorised over T.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence

import numpy as np

from custom_behaviors.contracts import ContactReport, ToolState
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.sim import ContactPoint

FINGERTIP_MAX_NORMAL_ANGLE_DEG = 45.0  # fingertip_contact: normal within this of -approach
WEIGHT_FLOOR_N = 1e-3  # newtons added to each point's weight: unloaded points still count
FINGERTIP_ZONE = 0.005  # m: on_fingertips is 1 up to this far back from the fingertips ...
FINGERTIP_RAMP = 0.005  # m: ... and falls linearly to 0 over this much further back
# (the pads are 18.5 mm long; a side press's contact centre sits 15-35 mm back, measured)


def _weighted_direction(points: Sequence[ContactPoint]) -> np.ndarray:
    """Unit force-weighted mean of the points' normals (world frame); zeros for no points."""
    if not points:
        return np.zeros(3)
    weights = np.array([point.normal_force for point in points]) + WEIGHT_FLOOR_N
    normal = weights @ np.array([point.normal_on_b for point in points])
    return normal / max(float(np.linalg.norm(normal)), 1e-9)


def summarize_contacts(
    points: Sequence[ContactPoint],
    link_names: Mapping[int, str],
    finger_links: Collection[int],
    tool: ToolState,
    step_force: float | None = None,
) -> ContactReport:
    """The report of one step from the robot's contact points with the target.

    Args:
        points: contacts with the robot as body A and the target as body B (so `normal_on_b`
            is the direction the target pushes the robot), world frame.
        link_names: the robot's PyBullet link index to URDF link name.
        finger_links: indices of the links that end in the fingertip pads.
        tool: the gripper after the step (its axes and fingertip position, world frame).
        step_force: the step's mean normal force on the robot from the target, newtons (None:
            the sum over `points`).
    """
    links = tuple(sorted({link_names[point.link_a] for point in points}))
    finger_points = [point for point in points if point.link_a in finger_links]
    # One direction for the fingers' whole contact patch: single points at an edge carry
    # arbitrary normals (often with zero force), the force-weighted mean does not.
    finger_normal = _weighted_direction(finger_points)
    max_cosine = np.cos(np.radians(FINGERTIP_MAX_NORMAL_ANGLE_DEG))
    fingertip = bool(finger_points) and float(finger_normal @ -tool.approach_axis) > max_cosine
    side = bool(points) and (not fingertip or len(finger_points) < len(points))
    if step_force is None:
        step_force = float(sum(point.normal_force for point in points))
    if not points:
        return ContactReport(links, fingertip, side, force=step_force)
    weights = np.array([point.normal_force for point in points]) + WEIGHT_FLOOR_N
    world_point = weights @ np.array([point.position_on_a for point in points]) / weights.sum()
    axes = np.column_stack([tool.gripper_x_axis, tool.gripper_y_axis, tool.approach_axis])
    return ContactReport(
        links,
        fingertip,
        side,
        point=(world_point - tool.fingertip_position) @ axes,
        normal=_weighted_direction(points) @ axes,
        force=step_force,
    )


def touching(episode: EpisodeRecord) -> np.ndarray:
    """(T,) bool: something of the robot touches the target (its contact normal is not zeros)."""
    return np.linalg.norm(np.asarray(episode.contact_normal, dtype=np.float64), axis=1) > 0.5


def back_from_tips(episode: EpisodeRecord) -> np.ndarray:
    """(T,) metres from the fingertips back along the fingers to the contact point.

    ~0 for a press with the pads' ends, more for the fingers' side or the hand; 0 at steps
    without contact (gate with `touching(episode)`).
    """
    return -np.asarray(episode.contact_point, dtype=np.float64)[:, 2]


def normal_angle_deg(episode: EpisodeRecord) -> np.ndarray:
    """(T,) degrees in [0, 180] between the contact normal and the reversed approach axis.

    0: the target pushes straight back along the fingers; 90: across them. 90 at steps without
    contact (the normal is zeros), so "within N degrees" for N < 90 is False there.
    """
    normal = np.asarray(episode.contact_normal, dtype=np.float64)
    return np.degrees(np.arccos(np.clip(-normal[:, 2], -1.0, 1.0)))


def on_fingertips(
    episode: EpisodeRecord, zone: float = FINGERTIP_ZONE, ramp: float = FINGERTIP_RAMP
) -> np.ndarray:
    """(T,) in [0, 1]: how much each step's contact is on the fingertip pads' ends.

    1 with the contact point up to `zone` metres back from the fingertips, falling linearly to 0
    at `zone + ramp`; 0 at steps without contact. No angle enters: a tip press tilted 45 or 75
    degrees is on the fingertips as much as a vertical one, which the boolean
    `fingertip_contact` is not.
    """
    if zone < 0 or ramp <= 0:
        raise ValueError(f"zone must be >= 0 and ramp > 0 (metres), got {zone}, {ramp}")
    closeness = np.clip((zone + ramp - back_from_tips(episode)) / ramp, 0.0, 1.0)
    return np.where(touching(episode), closeness, 0.0)


def normal_within(
    episode: EpisodeRecord, max_angle_deg: float, ramp_deg: float = 10.0
) -> np.ndarray:
    """(T,) in [0, 1]: the contact normal within `max_angle_deg` of the reversed approach axis.

    A soft version of `normal_angle_deg(episode) <= max_angle_deg`: 1 up to `max_angle_deg -
    ramp_deg / 2`, 0 from `max_angle_deg + ramp_deg / 2`, linear between (0.5 at the limit);
    0 at steps without contact.
    """
    if ramp_deg <= 0:
        raise ValueError(f"ramp_deg must be > 0 (degrees), got {ramp_deg}")
    inside = np.clip((max_angle_deg - normal_angle_deg(episode)) / ramp_deg + 0.5, 0.0, 1.0)
    return np.where(touching(episode), inside, 0.0)
