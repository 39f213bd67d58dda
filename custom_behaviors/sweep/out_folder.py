"""A sweep's folder: the resolved spec it was started with, and its trials.

    OUT/sweep.json            the spec (base, grid, seeds) and every trial's resolved settings
    OUT/trials/NAME/          one ordinary run directory per trial
    OUT/tune/                 Tune's own experiment records
    OUT/report.txt, OUT/curves.png   the report

The folder is bound to one comparison: a second spec in the same OUT would mix trials that do
not belong to one, so it is refused; the same spec again resumes the sweep. A spec that differs
only in [base] is the same comparison when every trial run so far resolves under it to the
settings it was run with: that is how a sweep goes on after a default changes (pin the old value
in [base]), and the folder then holds the new spec. A spec whose [seeds] adds seeds to the held
ones (in any order, none dropped) is the same comparison on more seeds: its trials run, those run
so far are kept.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.sweep.spec import PLUGINS, SweepSpec, Trial, plugin_file_name
from custom_behaviors.sweep.trial import trial_path
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.config import TrainConfig, renamed
from custom_behaviors.training.run_directory import RunDirectory

SWEEP_FILE = "sweep.json"
# Settings a trial's run may carry other than its spec gave: the threads it was resumed with,
# and a step budget extended by `train --resume --total-steps`.
RUN_TIME_SETTINGS = ("threads", "total_steps")


def check_out(out: Path, spec: SweepSpec, source: Path) -> list[str]:
    """Refuse an OUT that holds something other than this spec's sweep; writes nothing.

    Returns the sections in which the spec differs from the one OUT was started with: none,
    "base" when every trial run so far resolves alike under the new one, "seeds" when it only
    adds seeds."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: is a file, expected a folder for the sweep")
    if not out.is_dir() or not any(out.iterdir()):
        return []
    if not (out / SWEEP_FILE).is_file():
        raise UserError(
            f"--out {out}: the folder is not empty and holds no {SWEEP_FILE}, so it is "
            "not a sweep; give an empty or new folder"
        )
    held, given = read_sweep(out)["spec"], spec.to_dict()
    changed = spec_differences(held, given)
    if not set(changed) <= {"base", "seeds"} or (
        "seeds" in changed and not seeds_added(held, given)
    ):
        raise UserError(
            f"--out {out} holds a sweep of a different spec (it differs in {', '.join(changed)}): "
            f"{source} would mix its trials with those; give another --out, or the spec it was "
            f"started with (saved in {out / SWEEP_FILE})"
        )
    _check_trials_resolve_alike(out, spec)
    return changed


def spec_differences(held: dict[str, Any], given: dict[str, Any]) -> list[str]:
    """The sections (base, grid, seeds) in which two specs differ, compared portably."""
    held, given = _portable_spec(held), _portable_spec(given)
    return sorted(key for key in set(held) | set(given) if held.get(key) != given.get(key))


def seeds_added(held: dict[str, Any], given: dict[str, Any]) -> bool:
    """Whether `given`'s seeds are `held`'s and more (the same comparison on more seeds)."""
    before, after = held.get("seeds", []), given.get("seeds", [])
    return set(before) < set(after)


def settings_differences(held: dict[str, Any], given: dict[str, Any]) -> list[str]:
    """'KEY HELD there, GIVEN now' for each setting two runs' configs differ in, leaving out
    what a resume may change (`RUN_TIME_SETTINGS`)."""
    held, given = _portable_settings(held), _portable_settings(given)
    return [
        f"{key} {held.get(key)!r} there, {given.get(key)!r} now"
        for key in sorted(set(held) | set(given))
        if key not in RUN_TIME_SETTINGS and held.get(key) != given.get(key)
    ]


def _portable_spec(values: dict[str, Any]) -> dict[str, Any]:
    """A spec as compared with another: a setting renamed since under its new name, and a
    plugin file under its file name, as trial names give it. A spec names a file relative to
    itself and holds it resolved, so the same spec in another checkout (a sweep archived in
    benchmarks/results, resumed on a fresh machine) holds other folders."""
    grid = renamed(values.get("grid", {}))
    return {
        **values,
        "base": _portable_settings(renamed(values.get("base", {}))),
        "grid": {key: [_portable(key, value) for value in grid[key]] for key in grid},
    }


def _check_trials_resolve_alike(out: Path, spec: SweepSpec) -> None:
    """Refuse resuming trials whose runs were made under other defaults: the same spec text
    resolves to other settings once a default changes, and the sweep would mix the two."""
    found = trials_resolving_otherwise(out, spec.trials())
    if found:
        name, held, changed = found[0]
        raise UserError(
            f"--out {out}: trial {name} was run with other settings than this spec "
            f"gives today ({'; '.join(changed)}): a default changed since, or the spec did, "
            f"and resuming would mix runs of two settings. {_pin_hint(held, changed)}"
            "The trials here stay as they are"
        )


def trials_resolving_otherwise(
    folder: Path, trials: list[Trial]
) -> list[tuple[str, dict[str, Any], list[str]]]:
    """(name, the settings it ran with, how they differ) for each of `trials` whose run in
    `folder` was made with other settings than the trial resolves to today."""
    found = []
    for trial in trials:
        path = trial_path(folder, trial.name)
        if not (path / layout.CONFIG).is_file():
            continue
        held = RunDirectory(path).config().to_dict()
        changed = settings_differences(held, TrainConfig.from_settings(trial.settings).to_dict())
        if changed:
            found.append((trial.name, held, changed))
    return found


def write_sweep(out: Path, spec: SweepSpec, source: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    trials = [
        {"name": t.name, "setting": t.setting, "seed": t.seed, "settings": t.settings}
        for t in spec.trials()
    ]
    values = {"source": str(source), "spec": spec.to_dict(), "trials": trials}
    layout.write_json(out / SWEEP_FILE, values)


def read_sweep(out: Path) -> dict[str, Any]:
    path = Path(out) / SWEEP_FILE
    if not path.is_file():
        raise UserError(f"{out} is not a sweep folder: it has no {SWEEP_FILE}")
    try:
        values = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise UserError(f"{path} is damaged: {error}") from None
    if not isinstance(values, dict) or not {"spec", "trials"} <= set(values):
        raise UserError(f"{path} is damaged: expected an object with 'spec' and 'trials'")
    return values


def read_trials(out: Path) -> list[Trial]:
    trials = read_sweep(out)["trials"]
    return [Trial(t["name"], t["setting"], t["seed"], t["settings"]) for t in trials]


def _portable_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """A run's settings with each plugin file under its file name (see `_portable_spec`)."""
    return {key: _portable(key, value) for key, value in settings.items()}


def _pin_hint(held: dict[str, Any], changed: list[str]) -> str:
    """How to go on with the trials: pin, in [base], the value the first one was run with."""
    key = changed[0].split()[0]
    value = held.get(key)
    if value is None:
        return "Give another --out. "
    # json writes a string quoted and a bool lower-case, as TOML does.
    return (
        f"To go on with these trials, set what they were run with in the spec's [base] "
        f"(e.g. {key} = {json.dumps(value)}), or give another --out. "
    )


def _portable(key: str, value: Any) -> Any:
    return plugin_file_name(value) if key in PLUGINS else value
