"""A sweep's folder: the resolved spec it was started with, and its trials.

    OUT/sweep.json            the spec (base, grid, seeds) and every trial's resolved settings
    OUT/trials/NAME/          one ordinary run directory per trial
    OUT/tune/                 Tune's own experiment records
    OUT/report.txt, OUT/curves.png   the report

The folder is bound to one spec: a second spec in the same OUT would mix trials that do not
belong to one comparison, so it is refused; the same spec again resumes the sweep.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.sweep.spec import SweepSpec, Trial
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.config import renamed

SWEEP_FILE = "sweep.json"


def check_out(out: Path, spec: SweepSpec, source: Path) -> None:
    """Refuse an OUT that holds something other than this spec's sweep; writes nothing."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: is a file, expected a folder for the sweep")
    if not out.is_dir() or not any(out.iterdir()):
        return
    if not (out / SWEEP_FILE).is_file():
        raise UserError(
            f"--out {out}: the folder is not empty and holds no {SWEEP_FILE}, so it is "
            "not a sweep; give an empty or new folder"
        )
    held, given = read_sweep(out)["spec"], spec.to_dict()
    # A spec written before a setting was renamed is the same spec under the new name.
    held = {
        **held,
        "base": renamed(held.get("base", {})),
        "grid": renamed(held.get("grid", {})),
    }
    if held != given:
        changed = sorted(key for key in set(held) | set(given) if held.get(key) != given.get(key))
        raise UserError(
            f"--out {out} holds a sweep of a different spec (it differs in {', '.join(changed)}): "
            f"{source} would mix its trials with those; give another --out, or the spec it was "
            f"started with (saved in {out / SWEEP_FILE})"
        )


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
