"""How much of a learning policy's ranking survives a teacher model: Kendall tau-b between a
clean run's exact scores and the same scores through `--noise`.

    python benchmarks/score_noise_tau.py RUN_DIR [RUN_DIR ...] [--noise gauss:0.8]
        [--log-spread K] [--noise-seeds 20]

The paper reports this tau for its noisy teachers: about 0.8 at sigma^2 = 0.4 and 0.65 at 0.8,
over the episodes its runs scored. What the same noise leaves depends on how far apart the
scored episodes are, so the figure belongs to a teacher and a learning policy, not to the noise
alone. Each RUN_DIR is a finished run of a teacher without imperfections (its scores.sqlite
holds a learning policy's episodes with their exact scores). Printed per run: the standard
deviation of the exact scores, and the tau (mean over noise seeds) over the first 50 scores,
over all of them, and the median over windows of 25 consecutive scores (what one stretch of
training sees). `--log-spread K` first maps each score s to 10 ln(1 + K s / 10) / ln(1 + K), as
benchmarks/teachers/tip_vertical_wide.py does with K = 20.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from score_replay import log_spread, noisy_scores

from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.training.summary import format_table

FIRST = 50  # early training: the first scores of a run
WINDOW = 25  # one stretch of training: a few rounds of scores


def taus(exact: np.ndarray, given: np.ndarray) -> tuple[float, float, float]:
    """tau over the first FIRST scores, over all, and the median over WINDOW-score windows;
    skipped scores (NaN) are left out."""

    def tau(a: np.ndarray, b: np.ndarray) -> float:
        kept = ~np.isnan(b)
        return kendall_tau_b(a[kept], b[kept])

    windows = [
        tau(exact[start : start + WINDOW], given[start : start + WINDOW])
        for start in range(0, len(exact) - WINDOW + 1, WINDOW)
    ]
    return tau(exact[:FIRST], given[:FIRST]), tau(exact, given), float(np.nanmedian(windows))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--noise", default="gauss:0.8")
    parser.add_argument(
        "--log-spread",
        type=float,
        default=0.0,
        help="map each exact score s to 10 ln(1 + K s / 10) / ln(1 + K) first; 0: no map",
    )
    parser.add_argument("--noise-seeds", type=int, default=20, help="noise draws per run")
    args = parser.parse_args()
    if args.log_spread < 0:
        parser.error(f"--log-spread {args.log_spread:g}: expected K > 0 (0: no map)")
    rows = []
    for run in args.runs:
        settings = json.loads((run / "config.json").read_text())
        if settings.get("teacher_noise"):
            parser.error(f"{run}: its teacher had imperfections ({settings['teacher_noise']})")
        with ScoringBuffer(run / "scores.sqlite") as buffer:
            exact = buffer.scored().scores.astype(np.float64)
        if args.log_spread:
            exact = log_spread(exact, args.log_spread)
        draws = np.array(
            [
                taus(exact, noisy_scores(exact, settings["teacher"], args.noise, seed=seed))
                for seed in range(args.noise_seeds)
            ]
        )
        first, every, window = np.nanmean(draws, axis=0)
        rows.append(
            (
                run.name,
                str(len(exact)),
                f"{exact[:FIRST].std():.2f}",
                f"{first:.2f}",
                f"{every:.2f}",
                f"{window:.2f}",
            )
        )
    spread = f", log-spread {args.log_spread:g}" if args.log_spread else ""
    print(f"Kendall tau-b, exact scores against {args.noise}{spread}, {args.noise_seeds} seeds")
    headers = ("run", "scores", f"SD first {FIRST}", f"tau first {FIRST}", "tau all")
    print(format_table((*headers, f"tau, {WINDOW}-score windows (median)"), rows))


if __name__ == "__main__":
    main()
