"""How a run's learned reward ranks check-teacher's reference episodes (issues 14 and 16).

A run's `reward_fidelity` ranks the episodes its own policy made: once the policy has settled
near one behaviour, that says little about how the reward ranks the behaviour the teacher
wants. This scores the fixed reference episodes of `check-teacher` (random actions, both
styles' presses, a tilt sweep, slow, light and hard presses, late and brief presses, a hover)
with each run's final reward model, beside the teacher's own score of them. The last line is
the Kendall tau between learned returns and the teacher's scores over every reference episode.

    python benchmarks/reward_on_references.py RUN [RUN ...] [--teacher NAME]

RUN is a run directory (a sweep trial too) holding `reward_model.pt`; the teacher defaults to
the first run's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import REFERENCE_GROUPS, reference_episodes
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_ensemble import load_reward_model
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories")
    parser.add_argument("--teacher", help="who scores the references (default: each run's own)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per reference group")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    runs = [RunDirectory.open(path) for path in args.runs]
    judges = [args.teacher or run.config().teacher for run in runs]
    teachers = {name: load_teacher(name) for name in dict.fromkeys(judges)}
    models = [load_reward_model(run.path / "reward_model.pt") for run in runs]

    env = RobotTaskEnv()
    scores: dict[str, dict[str, list[float]]] = {name: {} for name in teachers}
    returns: dict[str, list[list[float]]] = {}
    for group, record in reference_episodes(env, REFERENCE_GROUPS, args.episodes, args.seed):
        for name, teacher in teachers.items():
            scores[name].setdefault(group.name, []).append(teacher.score(record))
        learned = [
            float(m.predict_rewards(record.observations, record.actions).sum()) for m in models
        ]
        returns.setdefault(group.name, []).append(learned)
    env.close()

    groups = list(returns)
    mean_returns = np.array([np.mean(returns[group], axis=0) for group in groups])
    rows = [
        [group]
        + [f"{np.mean(scores[name][group]):.2f}" for name in teachers]
        + [f"{value:.1f}" for value in mean_returns[index]]
        for index, group in enumerate(groups)
    ]
    # Over every reference episode, each run against the teacher it learned from (or --teacher).
    flat_returns = np.array([r for group in groups for r in returns[group]])
    taus = [
        kendall_tau_b(flat_returns[:, n], [s for g in groups for s in scores[judge][g]])
        for n, judge in enumerate(judges)
    ]
    blank = ["-"] * len(teachers)
    rows.append(["Kendall tau", *blank, *(f"{tau:.2f}" for tau in taus)])
    print(f"learned returns, mean of {args.episodes} reference episodes a group (seed {args.seed})")
    names = [f"run {n + 1}" for n in range(len(runs))]
    for n, (name, run) in enumerate(zip(names, runs, strict=True)):
        first = groups[int(np.argmax(mean_returns[:, n]))]
        print(f"{name}: {run.path} (judged by {judges[n]}; ranks {first!r} first)")
    print(format_table(["group", *(f"{name} score" for name in teachers), *names], rows))


if __name__ == "__main__":
    main()
