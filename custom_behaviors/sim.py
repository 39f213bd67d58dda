"""The one module that owns PyBullet: a simulation whose bodies are addressed by name."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Collection, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@contextlib.contextmanager
def _quiet_c_streams() -> Iterator[None]:
    """Silence what PyBullet's C code prints on import and connect ("pybullet build time",
    "argv[0]="): it would mix into the CLI's tables. Python-level output is untouched."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


with _quiet_c_streams():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient


@dataclass(frozen=True)
class ContactPoint:
    """One contact between two bodies, as PyBullet reports it (metres, newtons, world frame)."""

    link_a: int
    link_b: int
    position_on_a: np.ndarray
    normal_on_b: np.ndarray  # unit, from body B toward body A
    normal_force: float


class Simulation:
    """A headless PyBullet world with a fixed timestep.

    Args:
        timestep: physics step, seconds.
        substeps: physics steps per control step; `step()` advances them all.
    """

    def __init__(self, timestep: float, substeps: int) -> None:
        if timestep <= 0 or substeps < 1:
            raise ValueError(f"timestep must be > 0 and substeps >= 1, got {timestep}, {substeps}")
        with _quiet_c_streams():
            self.client = BulletClient(connection_mode=pybullet.DIRECT)
        self.timestep = timestep
        self.substeps = substeps
        self.client.setTimeStep(timestep)
        self.client.setGravity(0.0, 0.0, -9.81)
        self.bodies: dict[str, int] = {}
        self._saved_state: int | None = None
        # Every contact of the last step's substeps, as PyBullet's tuples, for `step_load`.
        self._step_points: list[tuple[Any, ...]] = []

    @property
    def control_period(self) -> float:
        """Seconds of simulated time per control step."""
        return self.timestep * self.substeps

    @contextlib.contextmanager
    def no_rendering(self) -> Iterator[None]:
        """Build scenes without the renderer re-uploading geometry for every body."""
        self.client.configureDebugVisualizer(self.client.COV_ENABLE_RENDERING, 0)
        try:
            yield
        finally:
            self.client.configureDebugVisualizer(self.client.COV_ENABLE_RENDERING, 1)

    def add_body(self, name: str, body_id: int) -> int:
        if name in self.bodies:
            raise ValueError(f"a body named {name!r} already exists")
        self.bodies[name] = body_id
        return body_id

    def load_urdf(
        self,
        name: str,
        path: str,
        base_position: Sequence[float],
        fixed: bool,
        self_collision: bool = False,
    ) -> int:
        flags = self.client.URDF_USE_INERTIA_FROM_FILE
        if self_collision:  # including parent-child pairs, which PyBullet otherwise skips
            flags |= (
                self.client.URDF_USE_SELF_COLLISION
                | self.client.URDF_USE_SELF_COLLISION_INCLUDE_PARENT
            )
        body = self.client.loadURDF(
            path, basePosition=list(base_position), useFixedBase=fixed, flags=flags
        )
        return self.add_body(name, body)

    def create_box(
        self,
        name: str,
        half_extents: Sequence[float],
        position: Sequence[float],
        rgba: Sequence[float],
        mass: float = 0.0,
    ) -> int:
        collision = self.client.createCollisionShape(self.client.GEOM_BOX, halfExtents=half_extents)
        visual = self.client.createVisualShape(
            self.client.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba
        )
        body = self.client.createMultiBody(mass, collision, visual, basePosition=list(position))
        return self.add_body(name, body)

    def joint_indices(self, body: str) -> dict[str, int]:
        """Joint name (from the URDF) to PyBullet index, for one body."""
        body_id = self.bodies[body]
        return {
            self.client.getJointInfo(body_id, index)[1].decode(): index
            for index in range(self.client.getNumJoints(body_id))
        }

    def link_indices(self, body: str) -> dict[str, int]:
        """Link name (from the URDF) to PyBullet index, for one body; the base is -1."""
        body_id = self.bodies[body]
        names = {self.client.getBodyInfo(body_id)[0].decode(): -1}
        for index in range(self.client.getNumJoints(body_id)):
            names[self.client.getJointInfo(body_id, index)[12].decode()] = index
        return names

    def contacts(self, body_a: str, body_b: str, link_b: int) -> list[ContactPoint]:
        """Contacts between body A (any link) and one link of body B."""
        points = self.client.getContactPoints(
            bodyA=self.bodies[body_a], bodyB=self.bodies[body_b], linkIndexB=link_b
        )
        return [
            ContactPoint(
                link_a=point[3],
                link_b=point[4],
                position_on_a=np.asarray(point[5]),
                normal_on_b=np.asarray(point[7]),
                normal_force=float(point[9]),
            )
            for point in points
        ]

    def save_state(self) -> None:
        """Remember the whole world; `restore_state` returns to it in microseconds."""
        self._saved_state = self.client.saveState()

    def restore_state(self) -> None:
        if self._saved_state is None:
            raise RuntimeError("restore_state() before save_state()")
        self.client.restoreState(stateId=self._saved_state)
        self._step_points = []

    def step(self) -> None:
        """Advance one control period, keeping each substep's contacts for `step_load`."""
        # Looked up once a step: BulletClient builds a new partial on every attribute lookup.
        step_simulation, contact_points = self.client.stepSimulation, self.client.getContactPoints
        points: list[tuple[Any, ...]] = []
        for _ in range(self.substeps):
            step_simulation()
            points.extend(contact_points())
        self._step_points = points

    def step_load(
        self,
        body_a: str,
        links_a: Collection[int] | None = None,
        body_b: str | None = None,
        link_b: int | None = None,
    ) -> tuple[float, np.ndarray]:
        """The load on body A (its links `links_a`, or all) from body B (one link `link_b`, or
        all; any other body if `body_b` is None), as the mean over the last control step's
        substeps: (the sum of the contact points' normal forces, newtons; their vector sum,
        (3,) newtons, world frame, the force that B pushes A with).

        A mean, not the last substep's sample: a stiff contact chatters at the physics rate,
        and a press held through a step can read 0 N at its last substep (measured: half the
        pressed steps of a learned press). Zeros after a reset, before any step.
        """
        a = self.bodies[body_a]
        b = None if body_b is None else self.bodies[body_b]
        total, vector = 0.0, np.zeros(3)
        for point in self._step_points:
            # PyBullet reports a pair either way round; its normal points from B toward A.
            for (body, link, other, other_link), sign in (
                ((point[1], point[3], point[2], point[4]), 1.0),
                ((point[2], point[4], point[1], point[3]), -1.0),
            ):
                if body != a or other == a or (links_a is not None and link not in links_a):
                    continue
                if (b is not None and other != b) or (link_b is not None and other_link != link_b):
                    continue
                total += point[9]
                vector += sign * point[9] * np.asarray(point[7])
        return total / self.substeps, vector / self.substeps

    def render(self, width: int, height: int, target: Sequence[float]) -> np.ndarray:
        """An RGB image (height, width, 3), uint8, from PyBullet's CPU tiny renderer."""
        view = self.client.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(target),
            distance=1.1,
            yaw=50.0,
            pitch=-30.0,
            roll=0.0,
            upAxisIndex=2,
        )
        projection = self.client.computeProjectionMatrixFOV(
            fov=50.0, aspect=width / height, nearVal=0.05, farVal=5.0
        )
        _, _, rgba, _, _ = self.client.getCameraImage(
            width,
            height,
            viewMatrix=view,
            projectionMatrix=projection,
            renderer=self.client.ER_TINY_RENDERER,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.client.disconnect()
