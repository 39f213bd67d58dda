"""A step's contact load is the mean over its physics substeps, not the last one's sample: a
press that chatters at the physics rate reads what it carried."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from custom_behaviors.sim import Simulation

ROBOT, CAP, TABLE = 1, 2, 3
HAND, FINGER = 8, 9


def _point(a: int, link_a: int, b: int, link_b: int, force: float, normal: tuple) -> tuple:
    """A PyBullet contact tuple: flag, body A, body B, link A, link B, position on A, position
    on B, normal on B (from B toward A), distance, normal force."""
    return (0, a, b, link_a, link_b, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), normal, 0.0, force)


class ScriptedClient:
    """Stands in for PyBullet: each stepSimulation makes the next substep's contacts current."""

    def __init__(self, substeps: list[list[tuple]]) -> None:
        self._substeps: Iterator[list[tuple]] = iter(substeps)
        self._current: list[tuple] = []

    def stepSimulation(self) -> None:  # noqa: N802 - PyBullet's name
        self._current = next(self._substeps)

    def getContactPoints(self) -> list[tuple]:  # noqa: N802
        return self._current


@pytest.fixture()
def sim() -> Iterator[Simulation]:
    simulation = Simulation(timestep=1.0 / 240.0, substeps=4)
    real_client = simulation.client
    simulation.bodies.update({"panda": ROBOT, "button": CAP, "table": TABLE})
    yield simulation
    simulation.client = real_client
    simulation.close()


def test_a_chattering_press_reads_its_mean_not_its_last_substep(sim: Simulation) -> None:
    up = (0.0, 0.0, 1.0)
    sim.client = ScriptedClient(
        [
            [_point(ROBOT, FINGER, CAP, 0, 120.0, up)],
            [_point(ROBOT, FINGER, CAP, 0, 80.0, up)],
            [_point(ROBOT, FINGER, CAP, 0, 0.0, up)],
            [],  # the contact broke at the last substep: a sample would read 0 N
        ]
    )
    sim.step()
    total, vector = sim.step_load("panda", body_b="button", link_b=0)
    assert total == pytest.approx(50.0)
    np.testing.assert_allclose(vector, [0.0, 0.0, 50.0])


def test_the_load_is_filtered_by_links_and_bodies_and_seen_from_either_side(
    sim: Simulation,
) -> None:
    up, side = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)
    contacts = [
        _point(ROBOT, FINGER, CAP, 0, 40.0, up),
        # PyBullet may report the pair either way round: the cap as A, its normal toward the cap.
        _point(CAP, 0, ROBOT, HAND, 20.0, (-1.0, 0.0, 0.0)),
        _point(ROBOT, 3, TABLE, -1, 100.0, up),  # an arm link on the table: no hand link
        _point(ROBOT, 4, ROBOT, 6, 500.0, side),  # the robot touching itself: never a load
    ]
    sim.client = ScriptedClient([contacts] * 4)
    sim.step()
    total, vector = sim.step_load("panda", links_a={HAND, FINGER})
    assert total == pytest.approx(60.0)
    np.testing.assert_allclose(vector, [20.0, 0.0, 40.0])
    assert sim.step_load("panda", links_a={FINGER})[0] == pytest.approx(40.0)
    assert sim.step_load("panda", body_b="table")[0] == pytest.approx(100.0)
    assert sim.step_load("panda")[0] == pytest.approx(160.0)  # every other body, every link
    # The cap's side of it: pushed back by the hand, the reverse vector.
    np.testing.assert_allclose(sim.step_load("button")[1], [-20.0, 0.0, -40.0])


def test_a_step_without_contact_keeps_no_load_from_the_one_before(sim: Simulation) -> None:
    sim.client = ScriptedClient([[_point(ROBOT, FINGER, CAP, 0, 10.0, (0.0, 0.0, 1.0))]] * 4)
    sim.step()
    assert sim.step_load("panda")[0] == pytest.approx(10.0)
    sim.client = ScriptedClient([[]] * 4)
    sim.step()
    assert sim.step_load("panda")[0] == 0.0
