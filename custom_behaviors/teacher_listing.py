"""The table behind `custom-behaviors teachers`: every installed teacher, loaded one by one.

Each registered teacher is imported only to read its description; one that fails to import is
listed with its error, so one broken plugin does not hide the others.
"""

from __future__ import annotations

from typing import NamedTuple

from custom_behaviors import registry
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import load_teacher_class


class TeacherRow(NamedTuple):
    """One installed teacher as listed."""

    name: str  # what `--teacher` takes
    description: str  # the teacher's one line, or why it failed to load
    source: str  # "distribution: module:Class"
    loaded: bool  # False: `description` is the load error


def teacher_rows() -> list[TeacherRow]:
    """The installed teachers by name, each imported on its own to read its description."""
    rows = []
    for name, info in registry.registered("teachers").items():
        source = f"{info.distribution}: {info.target}"
        try:
            description = load_teacher_class(name).description
        except UserError as error:
            rows.append(TeacherRow(name, f"FAILED TO LOAD: {error}", source, loaded=False))
            continue
        rows.append(TeacherRow(name, description, source, loaded=True))
    return rows


def teacher_table() -> str:
    """The installed teachers as an aligned text table: name, description, where from."""
    rows = teacher_rows()
    if not rows:
        return (
            "no teachers installed (entry point group "
            f"{registry.GROUPS['teachers']!r}); load one by 'path/to/file.py:Class' instead"
        )
    header = TeacherRow("name", "description", "from", loaded=True)
    name_width = max(len(row.name) for row in [header, *rows])
    description_width = max(len(row.description) for row in [header, *rows] if row.loaded)
    lines = []
    for row in [header, *rows]:
        if row.loaded:
            lines.append(
                f"{row.name:<{name_width}}  {row.description:<{description_width}}  {row.source}"
            )
        else:  # an error can be long: give it its own line under the source
            lines.append(
                f"{row.name:<{name_width}}  {'(broken)':<{description_width}}  {row.source}"
            )
            lines.append(f"{'':<{name_width}}    {row.description}")
    return "\n".join(line.rstrip() for line in lines)
