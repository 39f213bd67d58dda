"""`custom-behaviors sweep-archive OUT DEST`: the light part of a sweep, small enough to commit.

A sweep's folder is large (each trial's checkpoint holds SAC's replay buffer, ~24 MB at 100k env
steps, and its agent and reward model, ~8 MB, besides its recordings), so it cannot travel with
the code. What the report needs is small: the spec, and for each finished trial its config, its
metrics and its cached cross-teacher figures. The archive is itself a sweep folder:

- `custom-behaviors sweep-report DEST` prints the same tables and curves from it;
- copied to a new OUT, `custom-behaviors sweep SPEC --out OUT` counts its trials as finished and
  runs only the rest, so a measurement larger than one sitting carries over between checkouts.

Unfinished trials are left out: without their checkpoints they could not resume anyway. So the
report and curves are written anew from the archived trials, not copied: a live sweep's report
counts its running seeds in the "at N feedback" table, which its archive does not hold.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.sweep.cross_check import CACHE
from custom_behaviors.sweep.out_folder import (
    SWEEP_FILE,
    read_sweep,
    read_trials,
    seeds_added,
    spec_differences,
    trials_resolving_otherwise,
)
from custom_behaviors.sweep.trial import is_finished, trial_path
from custom_behaviors.training import run_directory as layout

# Per finished trial: what `sweep-report` reads. The cross-teacher cache stands in for the final
# model, which it was computed from.
TRIAL_FILES = (layout.CONFIG, layout.METRICS, CACHE)


def archive_sweep(
    out: Path, dest: Path, write_report: Callable[[Path], Any] | None = None
) -> list[str]:
    """Copy the light part of sweep `out` to `dest`; returns the names of the trials archived.

    `write_report(folder)` writes the archive's report into it (`report.write_report`, which
    needs matplotlib; None: no report). `dest` must not exist, or be an archive of the same
    sweep (it is then brought up to date, keeping the trials it holds that `out` has not
    finished). Written to a partial folder first, so a failure leaves `dest` as it was.
    """
    out, dest = Path(out), Path(dest)
    spec = read_sweep(out)["spec"]  # a clear error for a folder that is not a sweep
    if dest.exists() and not _is_archive_of(dest, out, spec):
        raise UserError(
            f"{dest} exists and is not an archive of the sweep in {out}: give a new folder"
        )
    partial = dest.with_name(dest.name + ".partial")
    shutil.rmtree(partial, ignore_errors=True)
    archived = []
    try:
        _copy(out / SWEEP_FILE, partial / SWEEP_FILE)
        for trial in read_trials(out):
            source = trial_path(out, trial.name)
            if not is_finished(source):
                # A trial archived before and not (or not yet again) finished in OUT, as when
                # OUT resumes it from an extended budget or was not made from this archive.
                source = trial_path(dest, trial.name)
                if not (dest.exists() and is_finished(source)):
                    continue
            target = trial_path(partial, trial.name)
            for name in TRIAL_FILES:
                if (source / name).is_file():
                    _copy(source / name, target / name)
            archived.append(trial.name)
        if write_report is not None:
            write_report(partial)
        if dest.exists():
            shutil.rmtree(dest)
        partial.rename(dest)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return archived


def _is_archive_of(dest: Path, out: Path, spec: dict[str, Any]) -> bool:
    """Whether `dest` archives the sweep in `out`: the same spec, or one that `out` went on
    from with more seeds or another [base] (see `out_folder`), whose archived trials resolve
    alike under the spec `out` holds now."""
    if not (dest / SWEEP_FILE).is_file():
        return False
    held = read_sweep(dest)["spec"]
    changed = spec_differences(held, spec)
    if "seeds" in changed and seeds_added(held, spec):  # `out` went on to more seeds
        changed.remove("seeds")
    if changed != ["base"]:
        return changed == []
    return not trials_resolving_otherwise(dest, read_trials(out))


def _copy(source: Path, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)
