"""What a run's r_theta pays a step, in the agent's units, beside the teacher's per-step intent.

For scripted vertical presses and flat-hand side presses pushed further and further past the
cap's top (through the click to the stop), a hover and random actions, and for any policies
given: the mean over steps 30-90 (the held part of a press) of 3 episodes each (seeds 100-102),
with the contact force then. The agent's units are r_theta standardized as the run last fitted
it, without an exploration bonus. Needs a scripted teacher (one with a per-step intent).

    python benchmarks/reward_per_step.py RUN [--policy MODEL.zip ...]

RUN is a run directory with a checkpoint; MODEL.zip an agent saved by training (a run's
model.zip), on RUN's robot.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import (
    fingertip_press,
    flat_press,
    hover,
    random_actions,
    run_episode,
)
from custom_behaviors.reward_learning.reward_ensemble import load_reward_model
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.agents import load_agent
from custom_behaviors.training.checkpoint import REWARD_MODEL_FILE, read_state
from custom_behaviors.training.evaluation import run_policy
from custom_behaviors.training.rewards import LearnedReward, intent_source
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table

HELD = slice(30, 90)  # steps of a scripted press that hold it (it is on the cap from ~11)
SEEDS = (100, 101, 102)
PUSHES_MM = (4, 6, 8, 10, 11, 12, 13, 15, 20, 30)  # past the cap's top; its stop is at 12
FLAT_PUSHES_MM = (6, 8, 10, 15)  # the light side press is 8, side_press's style 15


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the run whose last r_theta is read")
    parser.add_argument("--policy", type=Path, action="append", default=[], help="an agent .zip")
    args = parser.parse_args()
    run = RunDirectory.open(args.run)
    config, checkpoint = run.config(), run.latest_checkpoint()
    if checkpoint is None:
        raise SystemExit(f"{args.run} has no checkpoint to read r_theta from")
    scripted = intent_source(load_teacher(config.teacher))
    if scripted is None:
        raise SystemExit(f"{config.teacher} has no per-step intent to compare with")
    learned = LearnedReward(load_reward_model(checkpoint / REWARD_MODEL_FILE), "standardize")
    learned.load_state_dict(read_state(checkpoint).reward)
    env = RobotTaskEnv(robot=config.robot, task=config.task)

    cases: list[tuple[str, object]] = [
        (f"vertical press, {mm} mm past the top", fingertip_press(push=mm / 1000))
        for mm in PUSHES_MM
    ]
    cases += [
        (f"side press, {mm} mm past the top", flat_press(push=mm / 1000)) for mm in FLAT_PUSHES_MM
    ]
    cases += [("hover", hover), ("random actions", random_actions)]
    cases += [(f"policy {path}", load_agent(config, path, env=None)) for path in args.policy]
    rows = []
    for name, source in cases:
        rewards, intents, forces = [], [], []
        if name.startswith("policy"):
            episodes = run_policy(
                env,
                lambda obs, agent=source: agent.predict(obs, deterministic=True)[0],
                len(SEEDS),
                SEEDS[0],
            )
        else:
            episodes = [run_episode(env, source, seed) for seed in SEEDS]
        for episode in episodes:
            rewards.append(learned.predict_rewards(episode.observations, episode.actions)[HELD])
            intents.append(scripted.intent(episode)[HELD])
            forces.append(np.asarray(episode.contact_force)[HELD])
        rows.append(
            [
                name,
                f"{np.mean(rewards):.2f}",
                f"{np.mean(intents):.2f}",
                f"{np.median(np.concatenate(forces)):.1f}",
            ]
        )
    held = f"steps {HELD.start}-{HELD.stop}"
    print(f"r_theta of {checkpoint} ({config.robot}); {held}, seeds {SEEDS}")
    print(format_table(["episode", "agent reward", "intent", "force N (median)"], rows))


if __name__ == "__main__":
    main()
