"""A sweep spec (TOML): base train settings, a grid of settings to vary, and the seeds.

    [base]                      any TrainConfig field: one value
    teacher = "side_press"
    [grid]                      any TrainConfig field: a list of values (the grid is their product)
    label_mode = ["adaptive", "hard", "soft"]
    [seeds]
    values = [0, 1, 2]

Everything is checked here, before Ray starts or OUT is made: a typo found after an hour of
trials costs an hour. Errors name the spec key (`grid.label_mode[1]`) and what was expected.

A teacher, task or robot given as a file, `path/to/file.py:Class`, is read relative to the spec
file's folder (as paths in a config file are) and kept absolute: every trial's config.json then
names the file wherever `eval`, `view`, `train --resume` or `sweep-report` run, not only in the
folder the sweep was started from. Setting names (trial folders, report rows) use the file's
name and class only, so they do not depend on where the checkout lives.
"""

from __future__ import annotations

import difflib
import fnmatch
import itertools
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from custom_behaviors import registry
from custom_behaviors.errors import UserError
from custom_behaviors.training.config import TrainConfig, renamed
from custom_behaviors.training.example_episodes import check_example_settings

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, as a package (in the sweep extra)
    import tomli as tomllib  # type: ignore[no-redef]

SECTIONS = ("base", "grid", "seeds")
PLUGINS = {"teacher": "teachers", "robot": "robots", "task": "tasks"}  # setting: registry kind
KINDS = {int: "an integer", float: "a number", str: "a string"}
DEFAULT_THREADS = 1  # trials run side by side: one torch thread each (DESIGN.md's speed facts)


@dataclass(frozen=True)
class Trial:
    """One training run of the sweep: a grid point and a seed."""

    name: str  # its run directory's name under OUT/trials/
    setting: str  # the grid point's name, shared by its seeds
    seed: int
    settings: dict[str, Any]  # TrainConfig(**settings) is the run's config


@dataclass(frozen=True)
class SweepSpec:
    base: dict[str, Any]
    grid: dict[str, list[Any]]
    seeds: list[int]

    def to_dict(self) -> dict[str, Any]:
        return {"base": self.base, "grid": self.grid, "seeds": self.seeds}

    def points(self) -> list[dict[str, Any]]:
        """Every grid point, in the spec's order (the last key varies fastest)."""
        keys = list(self.grid)
        combinations = itertools.product(*self.grid.values())
        return [dict(zip(keys, values, strict=True)) for values in combinations]

    def trials(self) -> list[Trial]:
        """Seed by seed, every grid point at each seed: a sweep cut short (a sitting ends, a
        kill) leaves every setting with the same seeds done, so its table compares them."""
        trials = []
        for seed in self.seeds:
            for point in self.points():
                setting = setting_name(point)
                settings = {"threads": DEFAULT_THREADS, **self.base, **point, "seed": seed}
                trials.append(Trial(f"{setting}-seed{seed}", setting, seed, settings))
        return trials


def pick_trials(trials: list[Trial], patterns: list[str]) -> list[Trial]:
    """The trials whose names match any of the shell-style `patterns` (`--only`), in the spec's
    order; all of them for none. A pattern that matches no trial is refused: it is a typo, and
    running the others would look like having run it."""
    if not patterns:
        return trials
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(trial.name, pattern) for trial in trials):
            examples = ", ".join(trial.name for trial in trials[:3])
            raise UserError(
                f"--only {pattern!r} matches none of the spec's {len(trials)} trials (named as "
                f"under OUT/trials/, e.g. {examples}); expected a shell-style pattern such as "
                "'*-seed2' or 'teacher=tip_vertical,*'"
            )
    return [t for t in trials if any(fnmatch.fnmatchcase(t.name, p) for p in patterns)]


def setting_name(point: dict[str, Any]) -> str:
    """`label_mode=hard,teacher_noise=0.8`: readable in a folder name and a table row."""
    if not point:
        return "base"
    return ",".join(f"{key}={_slug(value)}" for key, value in point.items())


def _file_spec(value: Any) -> tuple[Path, str] | None:
    """(file, attribute) of a `path/file.py:Class` plugin spec (the registry's rule for a file
    spec, `custom_behaviors.registry.load`); None for a name or `package.module:Class`."""
    if not isinstance(value, str) or ":" not in value:
        return None
    location, _, attr = value.rpartition(":")
    if location.endswith(".py") or "/" in location or "\\" in location:
        return Path(location).expanduser(), attr
    return None


def _absolute(value: Any, root: Path) -> Any:
    """A file plugin spec with its file made absolute (a relative one read from `root`)."""
    found = _file_spec(value)
    if found is None or found[0].is_absolute():
        return value
    return f"{(root / found[0]).resolve()}:{found[1]}"


def plugin_file_name(value: Any) -> Any:
    """A `path/file.py:Class` plugin spec as `file.py:Class`, the same in every checkout; any
    other value as it is."""
    found = _file_spec(value)
    return value if found is None else f"{found[0].name}:{found[1]}"


def _slug(value: Any) -> str:
    value = plugin_file_name(value)  # the file's name, not its folders: machine-independent
    text = str(value) or "none"  # teacher_noise = "": a teacher without imperfections
    return text.replace("/", "_").replace(":", "_").replace(" ", "_")


def load_spec(path: Path) -> SweepSpec:
    """Read and check a spec file; raises UserError naming the key at fault."""
    try:
        with open(path, "rb") as stream:
            raw = tomllib.load(stream)
    except FileNotFoundError:
        raise UserError(f"sweep spec {str(path)!r}: no such file") from None
    except tomllib.TOMLDecodeError as error:
        raise UserError(f"sweep spec {str(path)!r} is not valid TOML: {error}") from None
    try:
        return parse_spec(raw, root=Path(path).parent)
    except UserError as error:
        raise UserError(f"sweep spec {str(path)!r}: {error}") from None


def parse_spec(raw: dict[str, Any], root: Path | None = None) -> SweepSpec:
    """The checked spec of a parsed TOML table; file plugin specs made absolute, a relative one
    read from `root` (the spec file's folder; default: the current folder)."""
    unknown = [key for key in raw if key not in SECTIONS]
    if unknown:
        raise UserError(f"unknown section [{unknown[0]}]; expected [base], [grid] and [seeds]")
    for section in SECTIONS:
        if not isinstance(raw.get(section, {}), dict):
            raise UserError(f"{section} must be a table [{section}], not {raw[section]!r}")
    sections = {}
    for section in ("base", "grid"):
        try:  # a setting's old name (max_scores) is its new one (max_feedback)
            sections[section] = renamed(raw.get(section, {}))
        except UserError as error:
            raise UserError(f"[{section}]: {error}") from None
    base = {key: _checked(f"base.{key}", key, value) for key, value in sections["base"].items()}
    grid = {
        key: _checked_list(f"grid.{key}", key, values) for key, values in sections["grid"].items()
    }
    seeds = _seeds(raw.get("seeds"))
    folder = Path.cwd() if root is None else Path(root)
    for key in PLUGINS:
        if key in base:
            base[key] = _absolute(base[key], folder)
        if key in grid:
            grid[key] = [_absolute(value, folder) for value in grid[key]]
    spec = SweepSpec(base, grid, seeds)
    _check_configs(spec)
    return spec


def _field_kinds() -> dict[str, type]:
    return {entry.name: type(entry.default) for entry in fields(TrainConfig)}


def _check_key(where: str, key: str) -> type:
    """The setting's type; refuses a key that is not a setting a sweep may vary."""
    kinds = _field_kinds()
    if key == "seed":
        raise UserError(f"{where}: seeds go in [seeds] values = [...], not in [base] or [grid]")
    if key not in kinds:
        close = difflib.get_close_matches(key, kinds, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"expected one of {', '.join(kinds)}"
        raise UserError(f"{where}: unknown setting {key!r}; {hint}")
    return kinds[key]


def _checked(where: str, key: str, value: Any) -> Any:
    kind = _check_key(where, key)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or isinstance(value, bool):
        raise UserError(f"{where} = {value!r}: expected {KINDS[kind]}")
    return value


def _checked_list(where: str, key: str, values: Any) -> list[Any]:
    _check_key(where, key)
    if not isinstance(values, list) or not values:
        raise UserError(f"{where} = {values!r}: expected a non-empty list of values to try")
    checked = [_checked(f"{where}[{index}]", key, value) for index, value in enumerate(values)]
    slugs = [_slug(value) for value in checked]
    for index, slug in enumerate(slugs):
        if slugs.index(slug) != index:
            raise UserError(f"{where}[{index}] = {values[index]!r}: given twice (as {slug!r})")
    return checked


def _seeds(section: dict[str, Any] | None) -> list[int]:
    if not section or "values" not in section:
        raise UserError("no seeds: add [seeds] values = [0, 1, 2]")
    extra = [key for key in section if key != "values"]
    if extra:
        raise UserError(f"seeds.{extra[0]}: unknown key; [seeds] takes only values = [...]")
    values = section["values"]
    if not isinstance(values, list) or not values:
        raise UserError(f"seeds.values = {values!r}: expected a non-empty list of integers")
    for index, seed in enumerate(values):
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise UserError(f"seeds.values[{index}] = {seed!r}: expected an integer seed")
        if values.index(seed) != index:
            raise UserError(f"seeds.values[{index}] = {seed}: given twice")
    return list(values)


def _check_configs(spec: SweepSpec) -> None:
    """Let TrainConfig refuse what it refuses, blaming the narrowest spec key."""
    for key, value in spec.base.items():
        _try_config(f"base.{key}", {key: value})
    for key, values in spec.grid.items():
        for index, value in enumerate(values):
            _try_config(f"grid.{key}[{index}]", {**spec.base, key: value})
    for point in spec.points():
        _try_config(f"grid point {setting_name(point)}", {**spec.base, **point})
    _check_plugins(spec)


def _check_plugins(spec: SweepSpec) -> None:
    """The teacher, robot and task each trial names must load, or every trial would fail."""
    defaults = {entry.name: entry.default for entry in fields(TrainConfig)}
    for key, kind in PLUGINS.items():
        if key not in defaults:
            continue
        places = {spec.base.get(key, defaults[key]): f"base.{key}"}
        places.update({value: f"grid.{key}[{i}]" for i, value in enumerate(spec.grid.get(key, []))})
        for value, where in places.items():
            try:
                registry.load(kind, value)
            except UserError as error:
                raise UserError(f"{where}: {error}") from None


def _try_config(where: str, settings: dict[str, Any]) -> None:
    try:
        check_example_settings(TrainConfig(**settings))
    except UserError as error:
        raise UserError(f"{where}: {error}") from None
