"""RUN/best/: the best evaluated policy is kept beside the final one, whole through a kill, and
read back on a resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from custom_behaviors.training.best_model import EVALUATION_FILE, BestModel, ranks_above
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import best_line
from tests.test_training import tiny_config


class Saved:
    """Stands in for the agent or reward model: writes what it is."""

    def __init__(self, text: str, fail: bool = False) -> None:
        self.text, self.fail = text, fail

    def save(self, path: Path) -> None:
        if self.fail:
            raise OSError(28, "No space left on device")
        Path(path).write_text(self.text)


def _evaluation(steps: int, style: float, score: float) -> dict[str, float | int | str]:
    return {
        "env_steps": steps,
        "style_success": style,
        "teacher_score": score,
        "feedback_used": steps // 100,
        "feedback_kind": "scores",
    }


def test_style_success_ranks_first_then_teacher_score_and_a_tie_keeps_the_earlier() -> None:
    held = _evaluation(5000, 0.8, 7.0)
    assert ranks_above(held, None)
    assert ranks_above(_evaluation(10000, 0.85, 2.0), held)
    assert not ranks_above(_evaluation(10000, 0.75, 9.9), held)
    assert ranks_above(_evaluation(10000, 0.8, 7.5), held)
    assert not ranks_above(_evaluation(10000, 0.8, 7.0), held)  # fewer env steps won it
    assert not ranks_above(_evaluation(10000, 0.8, float("nan")), held)


def test_the_best_is_kept_through_worse_evaluations_and_read_back(tmp_path: Path) -> None:
    run = RunDirectory.create(tmp_path / "run", tiny_config())
    best = BestModel(run)
    for steps, style, score in ((5000, 0.2, 3.0), (10000, 0.8, 8.0), (15000, 0.6, 9.0)):
        best.offer(_evaluation(steps, style, score), Saved(f"agent {steps}"), Saved(f"r {steps}"))
    assert (run.path / "best" / "model.zip").read_text() == "agent 10000"
    assert (run.path / "best" / "reward_model.pt").read_text() == "r 10000"
    kept = json.loads((run.path / "best" / EVALUATION_FILE).read_text())
    assert kept["env_steps"] == 10000
    # A resume reads it back: a worse evaluation after it does not replace it.
    again = BestModel(run)
    assert again.held == kept
    assert not again.offer(_evaluation(20000, 0.7, 9.5), Saved("later"), Saved("later"))
    assert again.summary() == {
        "best_env_steps": 10000,
        "best_style_success": 0.8,
        "best_feedback_used": 100,
    }
    assert sorted(p.name for p in run.path.iterdir()) == ["best", "config.json"]


def test_a_kill_mid_swap_or_a_full_disk_leaves_the_held_best_whole(tmp_path: Path) -> None:
    run = RunDirectory.create(tmp_path / "run", tiny_config())
    best = BestModel(run)
    best.offer(_evaluation(5000, 0.5, 5.0), Saved("agent 5000"), Saved("r"))
    (run.path / "best").rename(run.path / "best.old")  # killed between the two renames
    assert BestModel(run).held["env_steps"] == 5000
    (run.path / "best.old").rename(run.path / "best")
    with pytest.raises(OSError, match="No space"):
        best.offer(_evaluation(10000, 0.9, 9.0), Saved("agent", fail=True), Saved("r"))
    assert (run.path / "best" / "model.zip").read_text() == "agent 5000"
    assert not (run.path / "best.partial").exists()
    assert BestModel(run).held["env_steps"] == 5000


def test_the_summary_names_the_best_only_where_it_beat_the_final() -> None:
    final = {"style_success": 0.6, "feedback_kind": "scores"}
    best = {"best_style_success": 0.8, "best_env_steps": 50000, "best_feedback_used": 144}
    assert best_line({**final, **best}, Path("runs/x")) == (
        "best evaluation: 80% style success at 50000 env steps (144 scores); that policy is "
        "kept in runs/x/best/ (custom-behaviors eval runs/x --model best)"
    )
    assert best_line({**final, **best, "style_success": 0.8}, Path("runs/x")) is None
    assert best_line(final, Path("runs/x")) is None  # a run from before RUN/best/
