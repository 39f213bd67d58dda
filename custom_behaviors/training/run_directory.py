"""One folder per run: config, metrics as JSON lines, scores in SQLite, checkpoints, recordings.

RUN/config.json           resolved TrainConfig
RUN/metrics.jsonl         one JSON object a line, each with a "kind"
RUN/scores.sqlite         the scoring buffer, every score committed as given
RUN/checkpoint/           agent, replay buffer, reward model and loop state (resume point)
RUN/model.zip, RUN/reward_model.pt   the final agent and reward model
RUN/best/                 the agent and reward model of the best evaluation, and that evaluation
RUN/recordings/           rerun recordings of evaluation episodes
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.training.checkpoint import STATE_FILE, read_state
from custom_behaviors.training.config import TrainConfig

CONFIG, METRICS, SCORES = "config.json", "metrics.jsonl", "scores.sqlite"
CHECKPOINT, BEST = "checkpoint", "best"
FINAL_MODEL, FINAL_REWARD_MODEL = "model.zip", "reward_model.pt"
RECORDINGS = "recordings"


class RunDirectory:
    """A run's folder. `create` makes a new one; `open` checks an existing one."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)

    @classmethod
    def create(cls, path: Path, config: TrainConfig) -> RunDirectory:
        path = Path(path)
        if path.exists() and any(path.iterdir()):
            raise UserError(
                f"{path} already exists and is not empty; pick a new --run-dir or --resume it"
            )
        path.mkdir(parents=True, exist_ok=True)
        run = cls(path)
        _write_json_atomically(path / CONFIG, config.to_dict())
        return run

    @classmethod
    def open(cls, path: Path) -> RunDirectory:
        path = Path(path)
        if not path.is_dir():
            raise UserError(f"{path} is not a run directory (no such folder)")
        if not (path / CONFIG).is_file():
            raise UserError(f"{path} is not a run directory: it has no {CONFIG}")
        return cls(path)

    def config(self) -> TrainConfig:
        try:
            values = json.loads((self.path / CONFIG).read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise UserError(f"{self.path / CONFIG} is damaged: {error}") from None
        if not isinstance(values, dict):
            raise UserError(f"{self.path / CONFIG} is damaged: expected a JSON object")
        return TrainConfig.from_dict(values)

    def extend(
        self, total_steps: int | None = None, max_feedback: int | None = None
    ) -> TrainConfig:
        """Extend the run's step budget or change its feedback budget before a resume; returns the
        new config.

        Only these two can change: every other setting shaped what the run has learned so far.
        Raises UserError for a budget below what the run has already used.
        """
        config = self.config()
        checkpoint = self.latest_checkpoint()
        steps_done = read_state(checkpoint).env_steps if checkpoint else 0
        if total_steps is not None and total_steps <= steps_done:
            raise UserError(
                f"--total-steps {total_steps} does not extend the run: it has trained {steps_done} "
                f"env steps (of {config.total_steps}); give more than {steps_done}"
            )
        changes: dict[str, Any] = {
            k: v
            for k, v in (("total_steps", total_steps), ("max_feedback", max_feedback))
            if v is not None
        }
        finished = self.finished()
        if total_steps is not None and finished and finished.get("stopped") == "satisfied":
            # The run stopped because its teacher was satisfied; asked for more, it trains to the
            # new budget instead of stopping again at the next two evaluations.
            changes["stop_style_success"] = 0.0
        extended = TrainConfig.from_dict({**config.to_dict(), **changes})
        _write_json_atomically(self.path / CONFIG, extended.to_dict())
        self.log("extended", env_steps=steps_done, **changes)
        return extended

    @property
    def scores_path(self) -> Path:
        return self.path / SCORES

    @property
    def recordings(self) -> Path:
        return self.path / RECORDINGS

    @property
    def checkpoint(self) -> Path:
        return self.path / CHECKPOINT

    def log(self, kind: str, **values: Any) -> None:
        """Append one metrics line; flushed at once so a kill loses at most the line in flight."""
        record = {"kind": kind, "time": round(time.time(), 3), **values}
        with open(self.path / METRICS, "a") as stream:
            stream.write(json.dumps(record) + "\n")

    def metrics(self, kind: str | None = None) -> list[dict[str, Any]]:
        path = self.path / METRICS
        if not path.is_file():
            return []
        rows = []
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by a kill mid-write
            if kind is None or row.get("kind") == kind:
                rows.append(row)
        return rows

    def finished(self) -> dict[str, Any] | None:
        """The run's closing summary, if it finished and was not extended since; else None."""
        ends = [row for row in self.metrics() if row.get("kind") in ("summary", "extended")]
        return ends[-1] if ends and ends[-1]["kind"] == "summary" else None

    def new_checkpoint_folder(self) -> Path:
        return self.new_folder(CHECKPOINT)

    def commit_checkpoint(self, partial: Path) -> None:
        self.commit_folder(partial, CHECKPOINT)

    def latest_checkpoint(self) -> Path | None:
        return self.whole_folder(CHECKPOINT, STATE_FILE)

    def new_folder(self, name: str) -> Path:
        """An empty RUN/NAME.partial to write a folder's new contents into (`commit_folder`)."""
        partial = self.path / f"{name}.partial"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        return partial

    def commit_folder(self, partial: Path, name: str) -> None:
        """Swap a fully written RUN/NAME in; a kill at any moment leaves one whole folder."""
        current, old = self.path / name, self.path / f"{name}.old"
        shutil.rmtree(old, ignore_errors=True)
        if current.exists():
            os.replace(current, old)
        os.replace(partial, current)
        shutil.rmtree(old, ignore_errors=True)

    def whole_folder(self, name: str, last_file: str) -> Path | None:
        """RUN/NAME, or the RUN/NAME.old a kill mid-swap left, whichever holds `last_file`
        (the file written last); None if neither does."""
        for candidate in (self.path / name, self.path / f"{name}.old"):
            if (candidate / last_file).is_file():
                return candidate
        return None


def run_folders(paths: list[Path]) -> list[Path]:
    """The run directories among `paths` (those with a metrics.jsonl), a sweep's folder standing
    for its trials, in name order: what the benchmark scripts read."""
    found: list[Path] = []
    for path in paths:
        trials = Path(path) / "trials"
        found.extend(sorted(trials.iterdir()) if trials.is_dir() else [Path(path)])
    return [path for path in found if (path / METRICS).is_file()]


def _write_json_atomically(path: Path, values: dict[str, Any]) -> None:
    # Named by the process: two sweeps of one OUT (`--only`) write its sweep.json alike.
    partial = path.with_suffix(f".{os.getpid()}.partial")
    partial.write_text(json.dumps(values, indent=2) + "\n")
    os.replace(partial, path)


def write_json(path: Path, values: dict[str, Any]) -> None:
    _write_json_atomically(path, values)
