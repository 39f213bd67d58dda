"""Scripted reference episodes on the default env (the Panda, PushButton): presses of known kinds.

The policies read the env's privileged info (not the observation) and steer with the Panda's
4-D action (TCP translation x, y, z, then a tilt rate from pointing down toward -y; see
`custom_behaviors.robots.panda`): proportional control toward waypoints, then a push through the
cap. The tests use them to check the env and the teachers; `custom-behaviors check-teacher`
scores a fixed, seeded set of them, `REFERENCE_GROUPS`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord

# Underside of the horizontal fingers below the TCP: half the pads' 17.5 mm thickness.
FINGER_HALF_THICKNESS = 0.009
# Metres below the cap's rest height the presses aim for. The cap travels 12 mm, so PUSH
# bottoms it out (~50 N at the stop, measured), HARD_PUSH pushes on (~190 N) and LIGHT_PUSH
# stops short of the stop (~4 N, the cap's spring alone, and ~9 mm deep: past the 6 mm success).
PUSH = 0.015
HARD_PUSH = 0.030
LIGHT_PUSH = 0.008
ABOVE = 0.04  # m: the presses line up this far above the cap before they descend
HOVER_HEIGHT = 0.03  # m: the hover holds the fingertips this far above the cap's top
SLOW_SPEED = 0.25  # the slow press's actions are this fraction of the normal press's
TILT_READY = np.radians(1.0)  # a tilted press descends once within this of its tilt
TILT_SWEEP_DEG = (15.0, 30.0, 45.0, 60.0, 75.0)  # tilt 0 is the tip_vertical style group
# The late presses hold still at the start pose for this fraction of the episode, then press:
# a learning policy's first presses in a style come late like these, or brief.
LATE_START_FRACTION = 0.75
RANDOM_MIN_EPISODES = 10  # 45 pairs: enough to tell how many of them a teacher's scores tie

Policy = Callable[[RobotTaskEnv, dict[str, Any]], np.ndarray]
# The robots the scripts drive (the Panda, with or without its wrist sensor) and their task.
REFERENCE_ROBOTS = ("panda", "panda_wrist_force")
REFERENCE_TASK = "push_button"


def panda_tilt(approach_axis: np.ndarray) -> float:
    """The Panda's tilt (radians) of an approach axis (world): 0 pointing down, pi/2 toward -y.

    The same as `custom_behaviors.robots.panda.tilt_of`, which the core does not import: it
    finds plugins through the registry only.
    """
    return float(np.arctan2(-approach_axis[1], -approach_axis[2]))


def _toward(current: np.ndarray, target: np.ndarray, max_step: float) -> np.ndarray:
    return np.clip((target - current) / max_step, -1.0, 1.0)


def fingertip_press(tilt_deg: float = 0.0, push: float = PUSH, speed: float = 1.0) -> Policy:
    """A policy: gripper tilted `tilt_deg` toward -y, fingertips lined up above the cap, then
    down onto it, aiming `push` metres below its rest height; actions scaled by `speed`."""
    target_tilt = np.radians(tilt_deg)

    def policy(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
        button, tip = info["button_position"], info["fingertip_position"]
        above = button + np.array([0.0, 0.0, ABOVE])
        tilt = panda_tilt(info["approach_axis"])
        aligned = abs(tilt - target_tilt) < TILT_READY and np.linalg.norm((tip - above)[:2]) < 0.005
        descend = aligned or tip[2] < above[2] - 0.01
        target = button - np.array([0.0, 0.0, push]) if descend else above
        translation = _toward(tip, target, env.robot.max_step)
        turn = np.clip((target_tilt - tilt) / env.robot.max_tilt_step, -1.0, 1.0)
        return (speed * np.append(translation, turn)).astype(np.float32)

    return policy


tip_press = fingertip_press()  # tip_vertical's style: vertical, fingertips straight down


def flat_press(push: float = PUSH) -> Policy:
    """A policy: gripper turned parallel to the table, its fingers' underside lined up above the
    cap, then lowered onto it, aiming `push` metres below its rest height."""

    def policy(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
        button, tcp = info["button_position"], info["ee_position"]
        horizontal = panda_tilt(info["approach_axis"]) > np.pi / 2 - 0.05
        contact_height = button[2] + FINGER_HALF_THICKNESS
        above = np.array([button[0], button[1], contact_height + ABOVE])
        aligned = horizontal and np.linalg.norm((tcp - above)[:2]) < 0.005
        target = (
            np.array([button[0], button[1], contact_height - push])
            if aligned or tcp[2] < above[2] - 0.01
            else above
        )
        translation = _toward(tcp, target, env.robot.max_step)
        return np.append(translation, 1.0).astype(np.float32)

    return policy


side_press = flat_press()  # side_press's style: gripper flat, fingers' underside on the cap


def hover(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
    """Gripper vertical, fingertips held HOVER_HEIGHT above the cap's centre: never touching."""
    target = info["button_position"] + np.array([0.0, 0.0, HOVER_HEIGHT])
    translation = _toward(info["fingertip_position"], target, env.robot.max_step)
    turn = -np.clip(panda_tilt(info["approach_axis"]) / env.robot.max_tilt_step, -1.0, 1.0)
    return np.append(translation, turn).astype(np.float32)


def late(policy: Policy, start_fraction: float = LATE_START_FRACTION) -> Policy:
    """`policy`, after holding still (zero actions) for `start_fraction` of the episode."""

    def delayed(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
        if env.elapsed_steps < start_fraction * env.episode_length:
            return np.zeros(env.action_space.shape, dtype=np.float32)
        return policy(env, info)

    return delayed


def brief(policy: Policy) -> Policy:
    """`policy` until the button first registers a press, then the vertical hover above the cap:
    press and lift."""
    pressed = [False]  # this episode has registered a press (reset at its first step)

    def press_and_lift(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
        pressed[0] = bool(info["is_success"]) or (pressed[0] and env.elapsed_steps > 0)
        return hover(env, info) if pressed[0] else policy(env, info)

    return press_and_lift


def random_actions(env: RobotTaskEnv, info: dict[str, Any]) -> np.ndarray:
    """Uniform random actions from the env's action space (seeded by `run_episode`)."""
    return env.action_space.sample()


def run_episode(env: RobotTaskEnv, policy: Policy, seed: int) -> EpisodeRecord:
    """One full episode under a policy, as the record a teacher sees."""
    _, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, actions, infos = [], [], []
    truncated = False
    while not truncated:
        action = policy(env, info)
        observation, _, _, truncated, info = env.step(action)
        observations.append(observation)
        actions.append(action)
        infos.append(info)
    return EpisodeRecord.from_steps(observations, actions, infos)


@dataclass(frozen=True)
class ReferenceGroup:
    """A kind of reference episode: its name in tables, one line on what it does, its policy,
    the fewest episodes of it a set holds, and the group it is a late or brief version of."""

    name: str
    description: str
    policy: Policy
    min_episodes: int = 1
    variant_of: str | None = None


# A style's near misses: how each variant changes the press, and how tables describe it.
VARIANTS: dict[str, tuple[Callable[[Policy], Policy], str]] = {
    "late": (late, f"begun {LATE_START_FRACTION:.0%} into the episode"),
    "brief": (brief, "lifted to a hover once pressed"),
}


def variant_group(group: ReferenceGroup, kind: str, name: str | None = None) -> ReferenceGroup:
    """`group`'s press changed by VARIANTS[kind], named `name` or "KIND GROUP"."""
    change, description = VARIANTS[kind]
    return ReferenceGroup(
        name or f"{kind} {group.name}",
        f"{group.name}, {description}",
        change(group.policy),
        variant_of=group.name,
    )


def style_variants(
    groups: Sequence[ReferenceGroup], styles: Sequence[str]
) -> tuple[ReferenceGroup, ...]:
    """Late and brief versions of a teacher's style among `groups`, where it has none yet.

    `styles` names the groups in the style, best first. If one of them already has variants
    in `groups` (the built-in styles' presses do), nothing is added; otherwise the first one
    that is not itself a variant gets them: a plugin style's near misses, one pair, so that a
    style every press satisfies does not double the set.
    """
    by_name = {group.name: group for group in groups}
    varied = {group.variant_of for group in groups}
    in_style = [by_name[name] for name in styles if name in by_name]
    if any(group.name in varied for group in in_style):
        return ()
    for group in in_style:
        if group.variant_of is None:
            return tuple(variant_group(group, kind) for kind in VARIANTS)
    return ()


_TIP_STYLE = ReferenceGroup("tip_vertical style", "tips straight down, gripper vertical", tip_press)
_SIDE_STYLE = ReferenceGroup("side_press style", "fingers' underside, gripper flat", side_press)

REFERENCE_GROUPS: tuple[ReferenceGroup, ...] = (
    ReferenceGroup(
        "random",
        "uniform random actions (early training)",
        random_actions,
        min_episodes=RANDOM_MIN_EPISODES,
    ),
    _TIP_STYLE,
    _SIDE_STYLE,
    *(
        ReferenceGroup(
            f"tips tilt {tilt:g}", f"tip press, gripper tilted {tilt:g} deg", fingertip_press(tilt)
        )
        for tilt in TILT_SWEEP_DEG
    ),
    ReferenceGroup(
        "slow press",
        f"vertical tip press at {SLOW_SPEED:g} speed",
        fingertip_press(speed=SLOW_SPEED),
    ),
    ReferenceGroup(
        "light press",
        f"vertical tip press {LIGHT_PUSH * 1000:g} mm deep, ~4 N",
        fingertip_press(push=LIGHT_PUSH),
    ),
    ReferenceGroup(
        "hard press", "vertical tip press past the stop, ~190 N", fingertip_press(push=HARD_PUSH)
    ),
    # The light press again with the flat hand: without it the only light press a set holds is
    # a vertical one, and a reward learned from scores of the set can put a force preference on
    # the pose instead (it paid a light flat press like a hard one; benchmarks/README.md).
    ReferenceGroup(
        "light side press",
        f"side press {LIGHT_PUSH * 1000:g} mm deep, ~4 N",
        flat_press(push=LIGHT_PUSH),
    ),
    variant_group(_TIP_STYLE, "late", "late tip press"),
    variant_group(_TIP_STYLE, "brief", "brief tip press"),
    variant_group(_SIDE_STYLE, "brief", "brief side press"),
    variant_group(_SIDE_STYLE, "late", "late side press"),
    ReferenceGroup("hover", f"tips held {HOVER_HEIGHT * 100:g} cm above the cap", hover),
)


def reference_episodes(
    env: RobotTaskEnv, groups: Sequence[ReferenceGroup], episodes: int, seed: int
) -> Iterator[tuple[ReferenceGroup, EpisodeRecord]]:
    """Each group's episodes (`episodes`, or its `min_episodes` if more), group by group;
    episode i of every group is seeded `seed + i`, so every group presses the same button
    places."""
    for group in groups:
        for index in range(max(episodes, group.min_episodes)):
            yield group, run_episode(env, group.policy, seed + index)
