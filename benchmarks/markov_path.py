"""Can a path preference be paid step by step, so that SAC on its intent learns it?

    python benchmarks/markov_path.py [--seeds 3]

vertical_drop (benchmarks/teachers/) discounts a whole press after a way in from the side: an
intent that reads the episode's past, which no state shows, and SAC on it hovers. The
alternative is an intent of the state alone: a funnel (a cone standing on the cap's top, radius
FUNNEL_RADIUS + slope * height, up to FUNNEL_TOP), a share W of each step's intent paid for
being inside it (falling as exp(-outside / PATH_SCALE) outside), the rest vertical_drop's reach
and press, scaled by the same factor:

    intent = on_path * (W + (1 - W) * (0.3 * reach + 0.7 * press))

This scores scripted episodes under such intents, for several W and slopes: the vertical tip
press (over the cap, then down: the path), the side press and a 45-degree tip press (also from
above), the diagonal press (benchmarks/teachers/diagonal_press.py: straight at the cap from the
start pose, so low beside it before it is over it), a hover and random actions. It prints each
one's mean score (mean intent / full marks * 10, clipped, as ScriptedTeacher does) and, for each
press, its first pressed step and its steps low outside the funnel.
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reference_episodes import (
    fingertip_press,
    hover,
    random_actions,
    run_episode,
    side_press,
    tip_press,
)
from custom_behaviors.teachers._geometry import height_above, lateral_distance, proximity
from custom_behaviors.training.summary import format_table

FUNNEL_RADIUS = 0.022  # m at the cap's top, as vertical_drop's column
FUNNEL_TOP = 0.15  # m above the cap's top: the hand is free above it
PATH_SCALE = 0.01  # m outside the funnel at which a step keeps ~37%
FULL_MARKS_INTENT = 0.95  # vertical_drop's


def _diagonal_press():  # noqa: ANN202 - a policy, loaded from the file beside the teachers
    path = Path(__file__).parent / "teachers" / "diagonal_press.py"
    spec = importlib.util.spec_from_file_location("benchmark_diagonal_press", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.diagonal_press


def outside_funnel(episode: EpisodeRecord, slope: float) -> np.ndarray:
    """(T,) metres the fingertips are outside the funnel (0 inside it and above its top)."""
    lateral = lateral_distance(episode.fingertip_position, episode.button_position)
    height = height_above(episode.fingertip_position, episode.button_position)
    radius = FUNNEL_RADIUS + slope * np.maximum(height, 0.0)
    return np.where(height < FUNNEL_TOP, np.maximum(lateral - radius, 0.0), 0.0)


def path_intent(episode: EpisodeRecord, share: float, slope: float) -> np.ndarray:
    lateral = lateral_distance(episode.fingertip_position, episode.button_position)
    height = height_above(episode.fingertip_position, episode.button_position)
    reach = proximity(np.hypot(2.0 * lateral, height), 0.20)
    press = np.clip(episode.press_depth / 0.008, 0.0, 1.0)
    on_path = np.exp(-outside_funnel(episode, slope) / PATH_SCALE)
    return on_path * (share + (1.0 - share) * (0.3 * reach + 0.7 * press))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3, help="button places per policy")
    args = parser.parse_args()
    policies = {
        "vertical tips": tip_press,
        "side press": side_press,
        "tips tilt 45": fingertip_press(45.0),
        "diagonal": _diagonal_press(),
        "hover": hover,
        "random": random_actions,
    }
    env = RobotTaskEnv()
    episodes = {
        name: [run_episode(env, p, s) for s in range(args.seeds)] for name, p in policies.items()
    }
    for name, runs in episodes.items():
        pressed = [np.flatnonzero(e.is_success) for e in runs]
        if all(p.size for p in pressed):
            outside = [int(np.sum(outside_funnel(e, 0.3) > 0)) for e in runs]
            print(
                f"{name}: first pressed step {[int(p[0]) for p in pressed]}, "
                f"steps low outside the funnel (slope 0.3) {outside}"
            )
    rows = []
    for share in (0.0, 0.3, 0.5):
        for slope in (0.3, 0.5):
            scores = [
                np.mean(
                    [
                        min(10.0, 10.0 * path_intent(e, share, slope).mean() / FULL_MARKS_INTENT)
                        for e in runs
                    ]
                )
                for runs in episodes.values()
            ]
            rows.append((f"{share:g}", f"{slope:g}", *(f"{s:.2f}" for s in scores)))
    print()
    print(format_table(("W", "slope", *policies), rows))


if __name__ == "__main__":
    main()
