"""Start (or join) Ray and run a sweep's unfinished trials on Tune, with a progress line each.

Tune schedules the trials and collects their evaluations; what a trial is and how it resumes is
ours (`trial.run_trial`), so a sweep started again runs only what is not finished yet, with a
fresh Tune experiment each time.
"""

from __future__ import annotations

import logging
import os
import socket
import sys
import time
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.sweep.spec import Trial
from custom_behaviors.sweep.trial import is_finished, payload, run_trial, trial_path
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import feedback_cell

CONNECT_TIMEOUT_S = 5.0
TUNE_FOLDER = "tune"  # OUT/tune/: Tune's own experiment records (the run directories are ours)


def require_ray() -> None:
    """Raise UserError with the install line if the sweep extra is missing."""
    missing = []
    for module in ("ray.tune", "matplotlib"):
        try:
            __import__(module)
        except ImportError:
            missing.append(module.split(".")[0])
    if missing:
        raise UserError(
            f"sweeps need {' and '.join(missing)}, which are not installed; "
            'install the sweep extra: pip install -e ".[sweep]"'
        )


def check_address(address: str | None) -> None:
    """Refuse a HOST:PORT nothing answers at: Ray itself would retry for minutes, printing
    warnings, before it gave up."""
    if address is None or "://" in address or address == "auto":
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise UserError(f"--address {address!r}: expected HOST:PORT of a Ray head, e.g. head:6379")
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as error:
        raise UserError(
            f"--address {address}: no Ray head answers there ({error}); start one "
            "with `ray start --head` on that machine and give HEAD:6379"
        ) from None


def start_ray(address: str | None) -> None:
    """A local Ray with every core (quiet: no dashboard, no worker logs), or join `address`."""
    # Tune's plain reporter, silenced by verbose=0; its newer one prints a banner regardless.
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    import ray

    quiet = {"logging_level": logging.ERROR, "log_to_driver": False}
    if address is None:
        # "local": a new Ray of our own, never one that `ray start` left running on this machine.
        ray.init(address="local", num_cpus=os.cpu_count(), include_dashboard=False, **quiet)
        return
    try:
        ray.init(address=address, **quiet)
    except (ConnectionError, RuntimeError, ValueError) as error:
        raise UserError(
            f"--address {address}: could not join a Ray cluster there ({error}); "
            "start one with `ray start --head` and give HEAD:6379"
        ) from None


def result_line(name: str, path: Path) -> str:
    """A finished trial in one line, from its run directory's summary."""
    summaries = RunDirectory(path).metrics("summary")
    if not summaries:
        return f"{name}: no summary"
    s = summaries[-1]
    line = (
        f"{name}: style success {s['style_success']:.0%}, success {s['success']:.0%}, "
        f"teacher score {s['teacher_score']:.1f}, {s['env_steps']} env steps, "
        f"{feedback_cell(s)}, {s['wall_seconds']:.0f} s"
    )
    if "reference_first" in s:  # what its learned reward puts first (reference_ranking.py)
        line += f"; its reward ranks {s['reference_first']!r} first"
    return line


def evaluation_line(trial: dict[str, Any], result: dict[str, Any]) -> str:
    """A running trial's evaluation in one line, from what it reported to Tune."""
    kind = trial["settings"].get("feedback", "scores")
    used = result.get("feedback_used", result.get("scores_used", 0))
    return (
        f"{trial['name']}: {int(result['env_steps'])} env steps, style success "
        f"{result['style_success']:.0%}, {int(used)} {kind} used"
    )


def _progress_callback(total: int, done: int, out: Path) -> Any:
    """A Tune callback printing trials done / running and each finished trial's result line."""
    from ray import tune

    class SweepProgress(tune.Callback):
        def __init__(self) -> None:
            self.done, self.running, self.failed = done, 0, 0

        def _say(self, message: str) -> None:
            counts = f"[{self.done}/{total} done, {self.running} running"
            counts += f", {self.failed} failed]" if self.failed else "]"
            print(f"{counts} {message}", flush=True)

        def on_trial_start(self, iteration: int, trials: list, trial: Any, **info: Any) -> None:
            self.running += 1
            self._say(f"started {trial.config['trial']['name']}")

        def on_trial_result(
            self, iteration: int, trials: list, trial: Any, result: dict, **info: Any
        ) -> None:
            # A trial runs for up to an hour; each evaluation is a line, so the wait shows.
            if "style_success" in result:
                self._say(evaluation_line(trial.config["trial"], result))

        def on_trial_complete(self, iteration: int, trials: list, trial: Any, **info: Any) -> None:
            self.running, self.done = self.running - 1, self.done + 1
            name = trial.config["trial"]["name"]
            self._say(result_line(name, trial_path(out, name)))

        def on_trial_error(self, iteration: int, trials: list, trial: Any, **info: Any) -> None:
            self.running, self.failed = self.running - 1, self.failed + 1
            # Tune's copy in OUT/tune/ outlives the Ray session's temporary folder.
            error = Path(trial.path) / "error.txt" if trial.path else trial.error_file
            self._say(f"FAILED {trial.config['trial']['name']}: the error is in {error}")

    return SweepProgress()


def _trial_cpus(config: dict[str, Any]) -> dict[str, float]:
    """Each trial holds as many cores as it has torch threads (1 unless the spec says)."""
    return {"cpu": config["trial"]["settings"]["threads"]}


def run_sweep(
    trials: list[Trial],
    out: Path,
    address: str | None,
    max_concurrent: int | None,
    cross_episodes: int,
) -> list[str]:
    """Run every unfinished trial; returns the names of those that failed."""
    pending = [trial for trial in trials if not is_finished(trial_path(out, trial.name))]
    done = len(trials) - len(pending)
    print(
        f"sweep: {len(trials)} trial{'' if len(trials) == 1 else 's'}, {done} already finished, "
        f"{len(pending)} to run",
        flush=True,
    )
    if not pending:
        return []
    threads = max(trial.settings["threads"] for trial in trials)
    if max_concurrent is None and address is None:
        max_concurrent = max(1, (os.cpu_count() or 1) // threads)
    space = [payload(out, t.name, t.settings, cross_episodes) for t in pending]  # here, in cwd
    # Ray puts the driver's working folder on every worker's sys.path. Started from a source
    # checkout, that folder's custom_behaviors/ would shadow the installed package, which alone
    # holds custom_behaviors.teachers (the folders are mapped at install), so start from OUT.
    here = os.getcwd()
    out.mkdir(parents=True, exist_ok=True)
    os.chdir(out)
    try:
        start_ray(address)
    finally:
        os.chdir(here)
    import ray
    from ray import tune

    try:
        tuner = tune.Tuner(
            tune.with_resources(run_trial, _trial_cpus),
            param_space={"trial": tune.grid_search(space)},
            tune_config=tune.TuneConfig(
                max_concurrent_trials=max_concurrent,
                trial_name_creator=lambda trial: trial.config["trial"]["name"],
                trial_dirname_creator=lambda trial: trial.config["trial"]["name"],
            ),
            run_config=tune.RunConfig(
                # The pid too: two sweeps of one OUT (disjoint --only) may start in one second.
                name=time.strftime("sweep-%Y%m%d-%H%M%S-") + str(os.getpid()),
                storage_path=str((out / TUNE_FOLDER).resolve()),
                verbose=0,
                callbacks=[_progress_callback(len(trials), done, out)],
            ),
        )
        results = tuner.fit()
    finally:
        ray.shutdown()
    failed = [result.config["trial"]["name"] for result in results if result.error is not None]
    if failed:
        print(f"sweep: {len(failed)} trials failed: {', '.join(failed)}", file=sys.stderr)
    return failed
