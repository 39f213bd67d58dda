"""The best policy a run has evaluated, kept beside the final one: RUN/best/.

A run that ends on its step budget can end below what it once reached: tip_vertical under
`--teacher-noise integer`, seed 1, had 80% style success at 50k env steps and 60% at the 100k
cap (benchmarks/README.md, "Imperfect teachers with the scored examples"). Told only of the
final policy, the user would lose the better one; SB3's EvalCallback keeps a best model for the
same reason. An evaluation ranks above another by style success, then by teacher score; a tie
keeps the earlier one, reached with fewer env steps and less feedback.

RUN/best/model.zip, reward_model.pt   the agent and r_theta as they were at that evaluation
RUN/best/evaluation.json              that evaluation's metrics line, written last
"""

from __future__ import annotations

import json
import shutil
from typing import Any, Protocol

from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.run_directory import BEST, RunDirectory

EVALUATION_FILE = "evaluation.json"


class Saveable(Protocol):
    def save(self, path: Any) -> None: ...


def ranks_above(candidate: dict[str, Any], held: dict[str, Any] | None) -> bool:
    """Whether evaluation `candidate` is better than `held` (None: nothing held yet)."""
    if held is None:
        return True
    if candidate["style_success"] != held["style_success"]:
        return candidate["style_success"] > held["style_success"]
    return candidate["teacher_score"] > held["teacher_score"]  # NaN (no score) never ranks


class BestModel:
    """RUN/best/, kept up to date as evaluations come (`offer`); read back on a resume."""

    def __init__(self, run: RunDirectory) -> None:
        self.run = run
        self.held = self._read()

    def _read(self) -> dict[str, Any] | None:
        folder = self.run.whole_folder(BEST, EVALUATION_FILE)
        if folder is None:
            return None
        return json.loads((folder / EVALUATION_FILE).read_text())

    def offer(self, evaluation: dict[str, Any], agent: Saveable, reward_model: Saveable) -> bool:
        """Keep this evaluation's agent and reward model if it ranks above the held one."""
        if not ranks_above(evaluation, self.held):
            return False
        folder = self.run.new_folder(BEST)
        try:
            agent.save(folder / layout.FINAL_MODEL)
            reward_model.save(folder / layout.FINAL_REWARD_MODEL)
            layout.write_json(folder / EVALUATION_FILE, evaluation)
        except OSError:
            shutil.rmtree(folder, ignore_errors=True)  # a full disk: the held best stays whole
            raise
        self.run.commit_folder(folder, BEST)
        self.held = evaluation
        return True

    def summary(self) -> dict[str, Any]:
        """The best evaluation's figures, for the run's summary line (empty: none yet)."""
        if self.held is None:
            return {}
        return {
            "best_env_steps": self.held["env_steps"],
            "best_style_success": self.held["style_success"],
            "best_feedback_used": self.held["feedback_used"],
        }
