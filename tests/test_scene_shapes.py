"""Task shapes for viewers: they describe the bodies the task loaded, and survive JSON."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.recording.scene_model import SceneShape, shapes_from_json, shapes_to_json
from custom_behaviors.reference_episodes import tip_press


def _collision_center(client: Any, body: int, link: int) -> tuple[np.ndarray, tuple[float, ...]]:
    """World centre and PyBullet's dimensions of a body link's one collision shape (unrotated)."""
    ((_, _, _, dimensions, _, local_position, _),) = client.getCollisionShapeData(body, link)
    frame = (
        client.getBasePositionAndOrientation(body)[0]
        if link == -1
        else client.getLinkState(body, link, computeForwardKinematics=True)[0]
    )
    return np.add(frame, local_position), tuple(dimensions)


def test_push_button_shapes_are_the_bodies_it_loaded_at_every_step(env: Any) -> None:
    client, bodies = env.sim.client, env.sim.bodies
    shapes = {shape.name: shape for shape in env.task.scene_shapes()}
    assert set(shapes) == {"table", "button/base", "button/cap"}
    _, info = env.reset(seed=5)
    observations, actions, infos, sim_centers = [], [], [], []
    for _ in range(60):  # long enough for the scripted press to push the cap down
        action = tip_press(env, info)
        observation, _, _, _, info = env.step(action)
        observations.append(observation)
        actions.append(action)
        infos.append(info)
        sim_centers.append(
            [_collision_center(client, bodies["button"], link)[0] for link in (-1, 0)]
        )
    episode = EpisodeRecord.from_steps(observations, actions, infos)
    assert episode.press_depth.max() > 0.005  # the cap really moved
    sim_centers = np.array(sim_centers)
    np.testing.assert_allclose(shapes["button/base"].centers(episode), sim_centers[:, 0], atol=1e-6)
    cap = shapes["button/cap"].centers(episode)
    np.testing.assert_allclose(cap[:, :2], sim_centers[:, 1, :2], atol=1e-6)
    # The depth is read clamped to the cap's travel, and PyBullet's stop is soft (see the task):
    # past the stop the drawn cap rests on it, above the simulated one; before it, they agree.
    unclamped = episode.press_depth < 0.0115
    assert 0 < unclamped.sum() < len(episode)
    np.testing.assert_allclose(cap[unclamped, 2], sim_centers[unclamped, 1, 2], atol=1e-4)
    assert np.all(cap[~unclamped, 2] >= sim_centers[~unclamped, 1, 2] - 1e-6)

    table_center, table_dims = _collision_center(client, bodies["table"], -1)
    np.testing.assert_allclose(shapes["table"].center, table_center, atol=1e-9)
    np.testing.assert_allclose(np.multiply(shapes["table"].size, 2), table_dims, atol=1e-9)
    # PyBullet reports a URDF cylinder's collision shape as a mesh; its visual keeps the sizes.
    visual = {row[1]: row[3] for row in client.getVisualShapeData(bodies["button"])}
    for name, link in (("button/base", -1), ("button/cap", 0)):
        length, radius = visual[link][:2]
        assert shapes[name].size == pytest.approx((radius, length))


def test_shapes_round_trip_through_json_and_bad_ones_are_refused() -> None:
    shapes = (
        SceneShape("table", "box", (0.5, 0.5, 0.1), (0.0, 0.0, -0.1), (1, 2, 3)),
        SceneShape(
            "cap",
            "cylinder",
            (0.02, 0.01),
            (0.0, 0.0, -0.005),
            (4, 5, 6),
            anchor="button_position",
            sink="press_depth",
        ),
    )
    assert shapes_from_json(shapes_to_json(shapes)) == shapes
    with pytest.raises(ValueError, match="kind 'sphere'"):
        SceneShape("ball", "sphere", (0.1,), (0, 0, 0), (0, 0, 0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="a cylinder takes 2 sizes"):
        SceneShape("cap", "cylinder", (0.1, 0.2, 0.3), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="anchor 'lid_position' is not an episode field"):
        SceneShape("lid", "box", (0.1, 0.1, 0.1), (0, 0, 0), (0, 0, 0), anchor="lid_position")
