"""Learning curves of a sweep: style success against env steps and against feedback used.

One line per setting: the median over its seeds, with the min-max band. Seeds are evaluated at
the same env steps but not at the same scores used, so each seed's curve is read as a step
function (its latest evaluation at or before x) on the union of the seeds' x values. Past its
last evaluation a finished seed keeps its final value (a run that stopped satisfied stays at
its style success, and the median is not left to the slower seeds); a seed still training is
left out there rather than guessed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

# Feedback used: scores or answered preference queries, whichever the trial was taught by.
AXES = (("env_steps", "env steps"), ("feedback_used", "feedback used (scores or preferences)"))


def _with_feedback(row: dict[str, Any]) -> dict[str, Any]:
    """Rows written before preferences came hold scores_used only: that is their feedback."""
    if "feedback_used" in row or "scores_used" not in row:
        return row
    return {**row, "feedback_used": row["scores_used"]}


def values_at(
    runs: Sequence[Sequence[dict[str, Any]]],
    x_key: str,
    points: Sequence[float],
    ended: Sequence[bool] | None = None,
) -> np.ndarray:
    """Style success of each seed (rows) at each of `points` (columns): its latest evaluation
    at or before the point; NaN before its first, and past its last unless `ended[i]`."""
    runs = [[_with_feedback(row) for row in rows] for rows in runs]
    points = np.asarray(points, dtype=float)
    values = np.full((len(runs), len(points)), np.nan)
    for index, rows in enumerate(runs):
        order = np.argsort([row[x_key] for row in rows], kind="stable")  # ties: the later row
        x = np.array([rows[i][x_key] for i in order], dtype=float)
        y = np.array([rows[i]["style_success"] for i in order], dtype=float)
        latest = np.searchsorted(x, points, side="right") - 1
        inside = (latest >= 0) & ((points <= x[-1]) | bool(ended is not None and ended[index]))
        values[index, inside] = y[latest[inside]]
    return values


def seed_band(
    runs: Sequence[Sequence[dict[str, Any]]], x_key: str, ended: Sequence[bool] | None = None
) -> tuple[np.ndarray, ...]:
    """x, median, min and max of style success over seeds (NaN where no seed has a value);
    `ended[i]`: seed i finished, so its last value holds to the end of the axis."""
    xs = np.unique(np.concatenate([[_with_feedback(row)[x_key] for row in rows] for rows in runs]))
    values = values_at(runs, x_key, xs, ended)
    with np.errstate(all="ignore"):
        counted = ~np.all(np.isnan(values), axis=0)
        values = values[:, counted]
        return (
            xs[counted],
            np.nanmedian(values, axis=0),
            np.nanmin(values, axis=0),
            np.nanmax(values, axis=0),
        )


def plot_curves(
    settings: dict[str, Sequence[Sequence[dict[str, Any]]]],
    path: Path,
    ended: dict[str, Sequence[bool]] | None = None,
) -> None:
    """Write the two panels to `path` (PNG); settings without evaluations yet are left out.
    `ended[name][i]`: seed i of that setting finished (see `seed_band`)."""
    import matplotlib

    matplotlib.use("Agg")  # files only: no display on a cluster node or in CI
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    for (x_key, label), axis in zip(AXES, axes, strict=True):
        for index, (name, runs) in enumerate(settings.items()):
            if not runs:
                continue
            x, median, low, high = seed_band(runs, x_key, (ended or {}).get(name))
            color = f"C{index % 10}"
            axis.plot(x, 100 * median, color=color, label=f"{name} ({len(runs)} seeds)")
            axis.fill_between(x, 100 * low, 100 * high, color=color, alpha=0.2, linewidth=0)
        axis.set_xlabel(label)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("style success, % (median, min-max over seeds)")
    axes[0].set_ylim(-3, 103)
    if any(settings.values()):
        axes[1].legend(fontsize="small", loc="best")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
