"""The sweep report: a table per setting and learning curves, from the trials' metrics.jsonl.

It reads only what the trials wrote (kind "eval" rows, summaries, the cross-teacher cache), so
it works on a sweep that is still running or was stopped half way.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from custom_behaviors.sweep.cross_check import cross_style_success, installed_teachers
from custom_behaviors.sweep.curves import values_at
from custom_behaviors.sweep.out_folder import read_trials
from custom_behaviors.sweep.trial import is_finished, trial_path
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table

STYLE_TARGET = 0.9  # "reached the style" by default: at least 90% style success in an evaluation
# Feedback budgets at which the report reads each seed's style success: issue 14's comparison of
# scores and preferences reads 50, 100 and 300 items.
FEEDBACK_POINTS = (50, 100, 300)
REPORT_FILE, CURVES_FILE = "report.txt", "curves.png"


@dataclass
class SettingResult:
    """The seeds of one grid point, as far as they got."""

    name: str
    seeds: int = 0
    finished: int = 0
    evaluations: list[list[dict[str, Any]]] = field(default_factory=list)  # per seed with any
    ended: list[bool] = field(default_factory=list)  # per seed in `evaluations`: it finished
    # Per finished seed that reached the target. A seed still running counts once it ends, so a
    # live sweep and its archive (finished trials only) give one table, and "k of n" never
    # counts seeds that have not run.
    first_success: list[dict[str, Any]] = field(default_factory=list)
    final: dict[str, list[float]] = field(default_factory=dict)  # teacher -> per finished seed
    # Per finished seed whose last evaluation logged it: the reference group its final reward
    # ranks first, the teacher's score of that group, and the reference fidelity.
    reference: list[tuple[str, float, float]] = field(default_factory=list)


def collect(out: Path, cross_episodes: int, target: float = STYLE_TARGET) -> list[SettingResult]:
    """Every setting of the sweep in spec order, read from its trials' run directories; a
    seed's first success is its first evaluation at >= `target` style success."""
    results: dict[str, SettingResult] = {}
    for trial in read_trials(out):
        result = results.setdefault(trial.setting, SettingResult(trial.setting))
        result.seeds += 1
        path = trial_path(out, trial.name)
        evaluations = evaluation_history(path)
        if evaluations:
            result.evaluations.append(evaluations)
            result.ended.append(is_finished(path))
        reached = [row for row in evaluations if row["style_success"] >= target]
        if is_finished(path):
            result.finished += 1
            if reached:
                result.first_success.append(reached[0])
            figures = cross_style_success(path, cross_episodes) if cross_episodes > 0 else {}
            if not figures and evaluations:  # cross-evaluation off: the run's own teacher only
                figures = {evaluations[-1]["teacher"]: evaluations[-1]["style_success"]}
            for teacher, value in figures.items():
                result.final.setdefault(teacher, []).append(value)
            last = evaluations[-1] if evaluations else {}
            if "reference_first" in last:
                result.reference.append(
                    (
                        last["reference_first"],
                        last["reference_first_score"],
                        last["reference_fidelity"],
                    )
                )
    return list(results.values())


def evaluation_history(path: Path) -> list[dict[str, Any]]:
    """The run's evaluations by env steps; where a resume redid steps, the later row counts."""
    latest = {row["env_steps"]: row for row in RunDirectory(path).metrics("eval")}
    return [latest[steps] for steps in sorted(latest)]


def spread(values: Sequence[float], unit: str = "", percent: bool = False, digits: int = 0) -> str:
    """`median (min-max)` to `digits` decimals, or `-` when no seed has the figure."""
    if not values:
        return "-"
    scale, unit = (100.0, "%") if percent else (1.0, unit)
    low, mid, high = (f"{scale * float(f(values)):.{digits}f}" for f in (np.min, np.median, np.max))
    if low == high:
        return f"{mid}{unit}"
    between = " to " if low.startswith("-") else "-"  # "-0.25-0.50" would read as a range of two
    return f"{mid}{unit} ({low}{between}{high}{unit})"


def feedback_used(row: dict[str, Any]) -> int:
    """Feedback items used at an evaluation; rows from before preferences hold scores_used."""
    return int(row.get("feedback_used", row["scores_used"]))


def feedback_spread(rows: Sequence[dict[str, Any]]) -> str:
    """`spread` of the feedback used, naming its kind (`30 (20-60) scores`)."""
    kinds = sorted({row.get("feedback_kind", "scores") for row in rows})
    figure = spread([feedback_used(row) for row in rows])
    return figure if figure == "-" else f"{figure} {'/'.join(kinds)}"


def table(results: Sequence[SettingResult], target: float = STYLE_TARGET) -> str:
    teachers = installed_teachers()
    teachers += sorted({t for r in results for t in r.final} - set(teachers))
    header = (
        "setting",
        "finished",
        f"reached {target:.0%}",
        "env steps",
        "feedback used",
        "wall s",
        *[f"final {t}" for t in teachers],
    )
    rows = []
    for r in results:
        firsts = r.first_success
        rows.append(
            (
                r.name,
                f"{r.finished} of {r.seeds}",
                f"{len(firsts)} of {r.finished}",
                spread([row["env_steps"] for row in firsts]),
                feedback_spread(firsts),
                spread([row["wall_seconds"] for row in firsts]),
                *[spread(r.final.get(t, []), percent=True) for t in teachers],
            )
        )
    return format_table(header, rows)


def feedback_table(results: Sequence[SettingResult], points: Sequence[int]) -> str:
    """Style success per setting at each feedback budget in `points`, read as the curves are:
    each seed's latest evaluation at or before that much feedback used."""
    header = ("setting", *[f"at {point} feedback" for point in points])
    rows = []
    for r in results:
        values = values_at(r.evaluations, "feedback_used", points, r.ended)
        cells = []
        for column in values.T:
            seeds = [float(v) for v in column if not np.isnan(v)]
            cells.append(f"{spread(seeds, percent=True)} [{len(seeds)}]" if seeds else "-")
        rows.append((r.name, *cells))
    return format_table(header, rows)


def reference_table(results: Sequence[SettingResult]) -> str | None:
    """What the finished seeds' final rewards rank first of the reference episodes
    (training/reference_ranking.py); None if no trial logged it (older runs, a person)."""
    if not any(r.reference for r in results):
        return None
    header = ("setting", "final reward ranks first", "teacher score of it", "reference fidelity")
    rows = []
    for r in results:
        groups = [group for group, _, _ in r.reference]
        counts = sorted({g: groups.count(g) for g in groups}.items(), key=lambda kv: -kv[1])
        rows.append(
            (
                r.name,
                ", ".join(f"{group} ({count})" for group, count in counts) or "-",
                spread([score for _, score, _ in r.reference], digits=1),
                spread([fidelity for _, _, fidelity in r.reference], digits=2),
            )
        )
    return format_table(header, rows)


def write_report(
    out: Path,
    cross_episodes: int,
    target: float = STYLE_TARGET,
    feedback_points: Sequence[int] = FEEDBACK_POINTS,
) -> tuple[str, Path, Path]:
    """Write OUT/report.txt and OUT/curves.png; returns the tables and the two paths."""
    from custom_behaviors.sweep.curves import plot_curves

    results = collect(out, cross_episodes, target)
    text = table(results, target)
    note = (
        f"reached {target:.0%}: of the finished seeds, those with an evaluation at >= "
        f"{target:.0%} style success; env steps, feedback used (scores, or answered "
        "preference queries), wall s: at the first such evaluation, median "
        "(min-max) over those seeds; final T: style success of the final model judged by "
        "teacher T, over finished seeds (its own teacher: the run's final evaluation; the "
        f"others: {cross_episodes} episodes)"
    )
    if feedback_points:
        text += "\n\n" + feedback_table(results, feedback_points)
        note += (
            "\n\nat N feedback: style success at each seed's latest evaluation with at most N "
            "feedback items used, median (min-max) [seeds counted]; a seed still running is "
            "counted once it has used N, a finished one that used fewer keeps its final value"
        )
    references = reference_table(results)
    if references is not None:
        text += "\n\n" + references
        note += (
            "\n\nfinal reward ranks first: of the reference episodes check-teacher runs, the "
            "group with the highest mean learned return at each finished seed's last evaluation "
            "(seeds in brackets); teacher score of it and reference fidelity (Kendall tau "
            "against the teacher over all of them): median (min-max) over those seeds"
        )
    report, curves = Path(out) / REPORT_FILE, Path(out) / CURVES_FILE
    report.write_text(
        f"{text}\n\n" + "\n\n".join(textwrap.fill(part, 100) for part in note.split("\n\n")) + "\n"
    )
    plot_curves(
        {r.name: r.evaluations for r in results}, curves, {r.name: r.ended for r in results}
    )
    return text, report, curves
