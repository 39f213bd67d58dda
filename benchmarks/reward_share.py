"""What share of a run's wall time the reward model takes: its updates and the relabelling.

Reads what training already logs (each scoring round's `reward_update_seconds`,
`relabel_seconds` and `reward_steps` in metrics.jsonl, and the wall seconds of the last
evaluation), so it measures real runs as they ran, side by side with everything else on the
machine:

    python benchmarks/reward_share.py sweeps/teachers          # every trial of a sweep
    python benchmarks/reward_share.py runs/side_press-seed0    # or run directories
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from custom_behaviors.training.run_directory import RunDirectory, run_folders


def share(path: Path) -> dict[str, float] | None:
    """Rounds, wall seconds, and seconds in reward updates and relabelling, for one run."""
    run = RunDirectory(path)
    evaluations = run.metrics("eval")
    if not evaluations:
        return None
    last = evaluations[-1]["env_steps"]
    # Rounds after the last evaluation fall outside its wall seconds: leave them out.
    rounds = [row for row in run.metrics("scoring") if row["env_steps"] <= last]
    return {
        "rounds": len(rounds),
        "env_steps": last,
        "wall": evaluations[-1]["wall_seconds"],
        "update": sum(row.get("reward_update_seconds", 0.0) for row in rounds),
        "relabel": sum(row.get("relabel_seconds", 0.0) for row in rounds),
        # Adam steps a round per net (fewer than --reward-updates where --reward-fit-accuracy
        # stopped them); runs from before the count was logged show NaN.
        "steps_a_round": statistics.fmean(row.get("reward_steps", float("nan")) for row in rounds)
        if rounds
        else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path, help="run directories or sweep folders")
    args = parser.parse_args()
    header = f"{'run':<34} {'rounds':>6} {'steps':>7} {'wall s':>7} {'update s':>8} "
    print(header + f"{'relabel s':>9} {'share':>6} {'Adam steps a round':>18}")
    shares = []
    for path in run_folders(args.paths):
        figures = share(path)
        if figures is None:
            continue
        part = (figures["update"] + figures["relabel"]) / max(figures["wall"], 1e-9)
        shares.append(part)
        print(
            f"{path.name:<34} {figures['rounds']:>6} {figures['env_steps']:>7} "
            f"{figures['wall']:>7.0f} {figures['update']:>8.1f} {figures['relabel']:>9.2f} "
            f"{part:>6.1%} {figures['steps_a_round']:>18.0f}"
        )
    if shares:
        print(
            f"reward model's share of wall time over {len(shares)} runs: median "
            f"{statistics.median(shares):.1%} (range {min(shares):.1%}-{max(shares):.1%})"
        )


if __name__ == "__main__":
    main()
