"""Judge finished runs' final policies again, in today's env, by their own teachers.

For a change to what the env measures (session 18: `contact_force` became the step's mean
over its physics substeps, where it was the last substep's sample), this tells how a run's
figures read now. Each run's `model.zip` plays the evaluation layouts deterministically, as its
evaluations did; the table gives style success, the mean teacher score, and the share of
pressed steps whose contact force reads under 0.5 N (a chattering contact sampled between its
impacts reads ~0).

    python benchmarks/rejudge_runs.py RUN [RUN...] [--episodes 20]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.agents import load_agent
from custom_behaviors.training.evaluation import run_policy
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table

UNLOADED_N = 0.5  # newtons: a pressed step reading less carried no load


def rejudge(path: Path, episodes: int) -> list[str]:
    run = RunDirectory.open(path)
    config = run.config()
    agent = load_agent(config, run.path / "model.zip", env=None)
    env = RobotTaskEnv(robot=config.robot, task=config.task)
    try:
        records = run_policy(env, lambda obs: agent.predict(obs, deterministic=True)[0], episodes)
    finally:
        env.close()
    teacher = load_teacher(config.teacher)
    pressed = [np.asarray(record.is_success, dtype=bool) for record in records]
    forces = [np.asarray(record.contact_force) for record in records]
    unloaded = sum(int((f[p] < UNLOADED_N).sum()) for f, p in zip(forces, pressed))
    pressed_steps = sum(int(p.sum()) for p in pressed)
    return [
        run.path.name,
        f"{np.mean([teacher.satisfied(record) for record in records]):.0%}",
        f"{np.mean([teacher.score(record) for record in records]):.2f}",
        f"{unloaded / pressed_steps:.0%}" if pressed_steps else "-",
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories with a model.zip")
    parser.add_argument("--episodes", type=int, default=20, help="evaluation layouts (default 20)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = [rejudge(path, args.episodes) for path in args.runs]
    headers = ["run", "style success", "teacher score", f"pressed steps under {UNLOADED_N} N"]
    print(format_table(headers, rows))


if __name__ == "__main__":
    main()
