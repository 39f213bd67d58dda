"""Geometry shared by the scripted teachers: per-step angles and distances, vectorised over T.

Inputs are arrays over an episode's T steps: points in metres and axes as unit vectors, all in
the world frame (z up, table plane z = 0). Angles are in radians.
"""

from __future__ import annotations

import numpy as np


def _unit(axis: np.ndarray) -> np.ndarray:
    """Rows of `axis` (T, 3) scaled to unit length (the record's axes are unit up to round-off)."""
    return axis / np.linalg.norm(axis, axis=-1, keepdims=True)


def angle_from_vertical(axis: np.ndarray) -> np.ndarray:
    """Angle (T,) in radians in [0, pi] between each axis (T, 3) and world down (0, 0, -1)."""
    return np.arccos(np.clip(-_unit(axis)[:, 2], -1.0, 1.0))


def angle_from_horizontal(axis: np.ndarray) -> np.ndarray:
    """Angle (T,) in radians in [0, pi/2] between each axis (T, 3) and the table plane."""
    return np.arcsin(np.clip(np.abs(_unit(axis)[:, 2]), 0.0, 1.0))


def lateral_distance(point: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Horizontal (x, y) distance (T,) in metres between points (T, 3) and targets (T, 3)."""
    return np.linalg.norm(point[:, :2] - target[:, :2], axis=-1)


def height_above(point: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Signed height (T,) in metres of points (T, 3) above targets (T, 3); negative below."""
    return point[:, 2] - target[:, 2]


def closest_point_on_segment(start: np.ndarray, end: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Per step, the point (T, 3) on segment start-end (T, 3 each) closest to `point` (T, 3)."""
    direction = end - start
    length_sq = np.maximum(np.sum(direction * direction, axis=-1), 1e-12)
    fraction = np.clip(np.sum((point - start) * direction, axis=-1) / length_sq, 0.0, 1.0)
    return start + fraction[:, None] * direction


def proximity(distance: np.ndarray, scale: float) -> np.ndarray:
    """exp(-distance / scale) in (0, 1]: 1 at the target, ~0.37 at `scale` metres, never flat.

    An exponential rather than a Gaussian keeps a usable gradient far from the target, where
    an RL agent starts (the arm's start pose is ~0.3 m from the button).
    """
    return np.exp(-np.asarray(distance, dtype=np.float64) / scale)
