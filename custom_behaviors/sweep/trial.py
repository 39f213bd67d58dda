"""One sweep trial: an ordinary training run in its own run directory, reported to Tune.

The resume logic lives here, not in Tune: a trial is idempotent per run directory. A finished
run (its metrics.jsonl has a "summary" line) is left alone, an unfinished one resumes from its
checkpoint, a missing one starts. So a killed sweep, started again, loses at most the steps
since each running trial's last checkpoint, and `train --resume`, `eval` and `view` work on any
trial because it is nothing but a run directory. A trial stopped before its first checkpoint
starts again clean (a scripted teacher's scores cost nothing to give again), its cut start
moved aside, not deleted.
"""

from __future__ import annotations

import fnmatch
import os
import shutil
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.sweep.cross_check import cross_style_success
from custom_behaviors.teacher import load_teacher_class
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.run_directory import RunDirectory

TRIALS = "trials"  # OUT/trials/<setting>-seed<N>/: one run directory per trial


def trial_path(out: Path, name: str) -> Path:
    return Path(out) / TRIALS / name


def is_finished(path: Path) -> bool:
    """A run that wrote its summary line trained to its end and saved its final model; one
    extended since (`train --resume --total-steps`) has more to do."""
    return RunDirectory(path).finished() is not None


def payload(out: Path, name: str, settings: dict[str, Any], cross_episodes: int) -> dict[str, Any]:
    """What Tune hands a trial: plain values only, so it pickles to any node of a cluster."""
    return {
        "name": name,
        "run_dir": str(trial_path(out, name).resolve()),
        "settings": settings,
        "cross_episodes": cross_episodes,
        "cwd": os.getcwd(),
    }


def run_trial(config: dict[str, Any]) -> None:
    """Tune's function trainable: train (or resume) the trial's run, report every evaluation."""
    from ray import tune

    trial = config["trial"]
    # Tune runs trials in their own working folders; relative paths in settings (a teacher
    # given as path/file.py:Class) mean what they meant where the sweep was started.
    if Path(trial["cwd"]).is_dir():
        os.chdir(trial["cwd"])
    path = Path(trial["run_dir"])
    if is_finished(path):
        evaluations = RunDirectory(path).metrics("eval")
        if evaluations:
            tune.report(_reportable(evaluations[-1]))
        return
    trainer = open_trainer(path, TrainConfig.from_settings(trial["settings"]))
    trainer.evaluation_listeners.append(lambda metrics: tune.report(_reportable(metrics)))
    trainer.train()
    if trial["cross_episodes"] > 0:  # here, on the trial's own core, so the report stays cheap
        cross_style_success(path, trial["cross_episodes"])


def open_trainer(path: Path, config: TrainConfig) -> Any:
    """`Trainer.resume` for a run directory that exists, a new `Trainer` otherwise."""
    from custom_behaviors.training.trainer import Trainer

    if (path / layout.CONFIG).is_file():
        run = RunDirectory.open(path)
        if (
            run.latest_checkpoint() is not None
            or load_teacher_class(run.config().teacher).interactive
        ):
            return Trainer.resume(run, show_progress=False)
        # Stopped before its first checkpoint: resumed, the agent would start over with the
        # scores of the cut start, a head start no other seed had (benchmarks/README.md,
        # CrossQ, session 15). A person's scores are never set aside.
        path.rename(set_aside_path(path))
    if path.is_dir():
        leftovers = [entry.name for entry in path.iterdir()]
        if [name for name in leftovers if not fnmatch.fnmatchcase(name, "config.*partial")]:
            raise UserError(
                f"{path} holds {sorted(leftovers)} but no {layout.CONFIG}: not a run "
                "directory this sweep made; move it away and start the sweep again"
            )
        shutil.rmtree(path)  # killed while writing its config: nothing was trained yet
    return Trainer(config, RunDirectory.create(path, config), show_progress=False)


def set_aside_path(path: Path) -> Path:
    """A free name beside `path` for a trial's cut start: NAME.cut-start, .cut-start-2, ..."""
    candidate, number = path.with_name(f"{path.name}.cut-start"), 1
    while candidate.exists():
        number += 1
        candidate = path.with_name(f"{path.name}.cut-start-{number}")
    return candidate


def _reportable(metrics: dict[str, Any]) -> dict[str, Any]:
    # Tune keeps numbers; the judging teacher's name is in the run's own metrics.jsonl.
    return {key: value for key, value in metrics.items() if isinstance(value, (int, float))}
