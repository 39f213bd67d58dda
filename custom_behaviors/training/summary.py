"""Plain-text tables for the end of a run and for `eval`."""

from __future__ import annotations

from typing import Any, Sequence


def format_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(h) for h in header]] + [[_cell(value) for value in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


def summary_table(summaries: Sequence[dict[str, Any]]) -> str:
    header = ("teacher", "reward", "env steps", "scores used", "success", "style success", "teacher score", "wall s")
    rows = [
        (s["teacher"], s["reward"], s["env_steps"], s["scores_used"], f"{s['success']:.0%}",
         f"{s['style_success']:.0%}", s["teacher_score"], s["wall_seconds"])
        for s in summaries
    ]
    return format_table(header, rows)
