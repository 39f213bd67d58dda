"""One registry for plugins: robots, tasks and teachers.

Built-ins are registered through entry points exactly as a third-party package registers
its own, so the core never imports robots/, tasks/ or teachers/ by name. A spec is one of:

- a registered name, e.g. ``side_press`` (entry point group ``custom_behaviors.teachers``);
- ``package.module:ClassName``;
- ``path/to/file.py:ClassName``.

Entry points are read lazily, and only the one asked for is imported.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path

from custom_behaviors.errors import UserError

GROUPS: dict[str, str] = {
    "teachers": "custom_behaviors.teachers",
    "robots": "custom_behaviors.robots",
    "tasks": "custom_behaviors.tasks",
}


@dataclass(frozen=True)
class PluginInfo:
    """Where a registered plugin comes from, without importing it."""

    name: str
    target: str  # "module:attr"
    distribution: str  # the installed package that registers it


def _group(kind: str) -> str:
    if kind not in GROUPS:
        raise ValueError(f"unknown plugin kind {kind!r}; expected one of {sorted(GROUPS)}")
    return GROUPS[kind]


def registered(kind: str) -> dict[str, PluginInfo]:
    """The plugins of one kind registered by entry point, by name (nothing is imported)."""
    found: dict[str, PluginInfo] = {}
    for entry in entry_points(group=_group(kind)):
        dist = entry.dist.name if entry.dist is not None else "?"
        found.setdefault(entry.name, PluginInfo(entry.name, entry.value, dist))
    return dict(sorted(found.items()))


def _load_entry_point(kind: str, entry: EntryPoint) -> type:
    try:
        return entry.load()
    except Exception as error:  # a broken plugin: name it and its cause, not a traceback
        raise UserError(
            f"the {kind[:-1]} plugin {entry.name!r} ({entry.value}) failed to load: "
            f"{type(error).__name__}: {error}"
        ) from error


def _load_from_file(kind: str, spec: str, file_part: str, attr: str) -> object:
    path = Path(file_part).expanduser()
    if not path.is_file():
        raise UserError(f"{kind[:-1]} {spec!r}: no such file {str(path)!r}")
    module_name = f"_custom_behaviors_plugin_{path.stem}_{abs(hash(str(path.resolve())))}"
    module_spec = importlib.util.spec_from_file_location(module_name, path)
    if module_spec is None or module_spec.loader is None:
        raise UserError(f"{kind[:-1]} {spec!r}: {str(path)!r} is not a Python file")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[module_name] = module
    try:
        module_spec.loader.exec_module(module)
    except Exception as error:
        del sys.modules[module_name]
        raise UserError(
            f"{kind[:-1]} {spec!r}: importing {str(path)!r} failed: {type(error).__name__}: {error}"
        ) from error
    return _attribute(kind, spec, module, attr)


def _load_from_module(kind: str, spec: str, module_part: str, attr: str) -> object:
    try:
        module = importlib.import_module(module_part)
    except Exception as error:
        raise UserError(
            f"{kind[:-1]} {spec!r}: importing module {module_part!r} failed: "
            f"{type(error).__name__}: {error}"
        ) from error
    return _attribute(kind, spec, module, attr)


def _attribute(kind: str, spec: str, module: object, attr: str) -> object:
    try:
        return getattr(module, attr)
    except AttributeError:
        raise UserError(f"{kind[:-1]} {spec!r}: {attr!r} is not defined there") from None


def load(kind: str, spec: str) -> object:
    """The class (or factory) a spec names. Raises UserError with the choices if unknown."""
    group = _group(kind)
    if ":" in spec:
        location, _, attr = spec.rpartition(":")
        if not location or not attr:
            raise UserError(f"{kind[:-1]} {spec!r}: expected 'module:Class' or 'file.py:Class'")
        if location.endswith(".py") or "/" in location or "\\" in location:
            return _load_from_file(kind, spec, location, attr)
        return _load_from_module(kind, spec, location, attr)
    matches = [entry for entry in entry_points(group=group) if entry.name == spec]
    if not matches:
        known = ", ".join(registered(kind)) or "none"
        raise UserError(
            f"unknown {kind[:-1]} {spec!r}; installed {kind}: {known} "
            f"(or give 'package.module:Class' or 'path/to/file.py:Class')"
        )
    return _load_entry_point(kind, matches[0])
