"""The run's figures for the page, read from the run directory as training writes them.

Reading RUN/metrics.jsonl and RUN/config.json, rather than asking the trainer, keeps the page
off the training path and right after a restart: the files are the record.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any
from urllib.parse import quote

RERUN_WEB_PORT, RERUN_GRPC_PORT = 9090, 9876  # rerun's defaults, which `view --serve` uses


def _lines(run_dir: Path) -> list[dict[str, Any]]:
    path = run_dir / "metrics.jsonl"
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:  # the line a kill cut short
            continue
    return rows


def run_progress(run_dir: Path, scores_used: int, stage: int) -> dict[str, Any]:
    """Feedback used of the budget, the schedule's stage, and every evaluation so far
    (env steps, success, style success, scores used then): the learning curve's points."""
    try:
        config = json.loads((run_dir / "config.json").read_text())
        # max_scores: the setting's name in runs written before preferences came
        budget = int(config.get("max_feedback", config.get("max_scores")))
    except (OSError, ValueError, KeyError, TypeError):
        budget = None
    rows = _lines(run_dir)
    evaluations = [
        {
            "env_steps": row.get("env_steps"),
            "success": row.get("success"),
            "style_success": row.get("style_success"),
            "scores_used": row.get("scores_used"),
        }
        for row in rows
        if row.get("kind") == "eval"
    ]
    steps = [row["env_steps"] for row in rows if isinstance(row.get("env_steps"), int)]
    # The schedule moves to stage 2 for good: by the page's button or by a round's mean score.
    stages = [row.get("stage", 1) for row in rows if row.get("kind") == "scoring"]
    stage = max([stage, *stages])
    return {
        "scores_used": scores_used,
        "budget": budget,
        "stage": stage,
        "env_steps": max(steps, default=0),
        "evaluations": evaluations,
    }


def rerun_view(run_dir: Path, host: str) -> dict[str, str]:
    """The command that serves the run's rerun view, and the URL its web viewer will have."""
    shown = "127.0.0.1" if host in ("0.0.0.0", "::", "") else host
    grpc = f"rerun+http://{shown}:{RERUN_GRPC_PORT}/proxy"
    return {
        "command": f"custom-behaviors view {run_dir} --serve",
        "url": f"http://{shown}:{RERUN_WEB_PORT}/?url={quote(grpc, safe='')}",
    }
