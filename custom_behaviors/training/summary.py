"""Plain-text tables for the end of a run and for `eval`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from custom_behaviors.training.config import TrainConfig


def format_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(h) for h in header]] + [[_cell(value) for value in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip() for row in cells
    ]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


def feedback_cell(row: dict[str, Any]) -> str:
    """`30 scores`, `120 preferences`: the feedback used and its kind (rows from before
    preferences have only scores_used)."""
    return f"{row.get('feedback_used', row['scores_used'])} {row.get('feedback_kind', 'scores')}"


def summary_table(summaries: Sequence[dict[str, Any]]) -> str:
    header = (
        "teacher",
        "reward",
        "env steps",
        "feedback used",
        "success",
        "style success",
        "teacher score",
        "wall s",
    )
    rows = [
        (
            s["teacher"],
            s["reward"],
            s["env_steps"],
            feedback_cell(s),
            f"{s['success']:.0%}",
            f"{s['style_success']:.0%}",
            s["teacher_score"],
            s["wall_seconds"],
        )
        for s in summaries
    ]
    return format_table(header, rows)


def stop_line(summary: dict[str, Any], config: TrainConfig) -> str:
    """Why the run ended, in one line under the table."""
    steps = summary["env_steps"]
    if summary.get("stopped") == "satisfied":
        return (
            f"stopped at {steps} env steps: style success >= {config.stop_style_success:.0%} at "
            f"{config.stop_evaluations} evaluations in a row "
            f"(--full-budget trains all --total-steps)"
        )
    return f"stopped at {steps} env steps: the step budget (--total-steps {config.total_steps})"


def reference_line(summary: dict[str, Any]) -> str | None:
    """What the learned reward puts first among the reference episodes, in one line (None
    where the run logs no reference ranking: reference_ranking.py says when)."""
    if "reference_first" not in summary:
        return None
    return (
        f"learned reward: ranks {summary['reference_first']!r} first of the reference episodes "
        f"(the teacher scores it {summary['reference_first_score']:.1f}); "
        f"reference fidelity {summary['reference_fidelity']:.2f}"
    )


def best_line(summary: dict[str, Any], run_path: Path) -> str | None:
    """Where to find the best evaluated policy, when it did better than the final one (None:
    the final one is as good, or the run kept none)."""
    if summary.get("best_style_success", -1.0) <= summary["style_success"]:
        return None
    return (
        f"best evaluation: {summary['best_style_success']:.0%} style success at "
        f"{summary['best_env_steps']} env steps ({summary['best_feedback_used']} "
        f"{summary.get('feedback_kind', 'scores')}); that policy is kept in {run_path}/best/ "
        f"(custom-behaviors eval {run_path} --model best)"
    )


def recheck_line(summary: dict[str, Any]) -> str | None:
    """How many episodes the run asked the teacher about again (None: rechecks were off)."""
    if "asked_again" not in summary:
        return None
    if summary.get("revisions_counted"):  # a person's own revisions are not told apart
        return (
            f"asked again or revised: {summary['asked_again']} of the "
            f"{summary['episodes_scored']} episodes scored (--recheck-scores); "
            f"{summary['scores_used']} scores in all"
        )
    return (
        f"asked again: {summary['asked_again']} of the {summary['episodes_scored']} episodes "
        f"scored were surprising (--recheck-scores); {summary['scores_used']} scores in all"
    )
