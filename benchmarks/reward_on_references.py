"""How a run's learned reward ranks check-teacher's reference episodes (issues 14 and 16).

A run's `reward_fidelity` ranks the episodes its own policy made: once the policy has settled
near one behaviour, that says little about how the reward ranks the behaviour the teacher
wants. This scores the fixed reference episodes of `check-teacher` (random actions, both
styles' presses, a tilt sweep, slow, light and hard presses, late and brief presses, a hover)
with each run's final reward model, beside the teacher's own score of them (training logs the
same ranking at every evaluation: custom_behaviors/training/reference_ranking.py). The last line
is the Kendall tau between learned returns and the teacher's scores over every reference
episode.

    python benchmarks/reward_on_references.py RUN [RUN ...] [--teacher NAME]

RUN is a run directory (a sweep trial too) holding `reward_model.pt`; the teacher defaults to
the first run's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_ensemble import load_reward_model
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.reference_ranking import ReferenceRanking
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories")
    parser.add_argument("--teacher", help="who scores the references (default: each run's own)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per reference group")
    args = parser.parse_args()
    runs = [RunDirectory.open(path) for path in args.runs]
    judges = [args.teacher or run.config().teacher for run in runs]
    robots = [run.config().robot for run in runs]
    # The product's own ranking (logged at every evaluation), one per judge and robot: the same
    # episodes (a sensing robot's physics is the plain one's), observed as each run observes.
    teachers = {name: load_teacher(name) for name in judges}
    rankings = {
        (name, robot): ReferenceRanking(teachers[name], args.episodes, robot)
        for name, robot in dict.fromkeys(zip(judges, robots))
    }
    models = [load_reward_model(run.path / "reward_model.pt") for run in runs]
    returns = [
        rankings[judge, robot].returns(model)
        for model, judge, robot in zip(models, judges, robots, strict=True)
    ]
    any_ranking = next(iter(rankings.values()))
    means = [any_ranking.group_means(values) for values in returns]
    scores = {
        name: rankings[name, robot].group_means(rankings[name, robot].scores)
        for name, robot in dict.fromkeys(zip(judges, robots))
    }

    rows = [
        [group]
        + [f"{scores[name][group]:.2f}" for name in teachers]
        + [f"{run_means[group]:.1f}" for run_means in means]
        for group in means[0]
    ]
    taus = [
        kendall_tau_b(values, rankings[judge, robot].scores)
        for values, judge, robot in zip(returns, judges, robots, strict=True)
    ]
    rows.append(["Kendall tau", *["-"] * len(teachers), *(f"{tau:.2f}" for tau in taus)])
    print(f"learned returns, mean of {args.episodes} reference episodes a group")
    names = [f"run {n + 1}" for n in range(len(runs))]
    for n, (name, run) in enumerate(zip(names, runs, strict=True)):
        first = max(means[n], key=means[n].__getitem__)
        print(f"{name}: {run.path} (judged by {judges[n]}; ranks {first!r} first)")
    # A plugin teacher is named by its path; its column goes by the class's own name.
    headers = [f"{teacher.name} score" for teacher in teachers.values()]
    print(format_table(["group", *headers, *names], rows))


if __name__ == "__main__":
    main()
