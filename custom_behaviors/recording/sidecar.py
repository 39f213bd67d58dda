"""The .npz written beside each .rrd: the arrays a recording was made from.

`custom-behaviors view` rebuilds one merged recording from these files rather than from the
.rrd files, so it can pick episodes, give every trace its own entity root and lay them all out
in one blueprint without re-running any policy. The format is plain arrays (no pickles):

- `format`, `application_id`, `urdf_path`, `urdf_text`, `joint_names`, `robot_base_position`,
  `task_shapes` (JSON text, `custom_behaviors.recording.scene_model`), `trace_count`;
- per trace i: `trace{i}.label`, `trace{i}.teacher`, `trace{i}.learned_reward` (T,),
  `trace{i}.intent` (T,), and `trace{i}.episode.<field>` for every array of `EpisodeRecord`
  (`touching_links` as JSON text).

The URDF's text is kept, not only its path: the path usually lies in the temp directory, which
may be gone by the time someone views an old run.
"""

from __future__ import annotations

import json
import os
import uuid
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from custom_behaviors.cached_files import text_file
from custom_behaviors.episode import CONTACT_FIELDS, EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.recording.scene_model import SceneModel, shapes_from_json, shapes_to_json
from custom_behaviors.recording.trace import EpisodeTrace

FORMAT = "custom-behaviors-traces/1"
_ARRAY_FIELDS = tuple(
    entry.name for entry in fields(EpisodeRecord) if entry.name != "touching_links"
)


@dataclass(frozen=True)
class SidecarContents:
    """What one sidecar holds: the traces and what is needed to draw the robot again."""

    traces: tuple[EpisodeTrace, ...]
    scene_model: (
        SceneModel  # its URDF is a file that exists now (rewritten from the stored text if needed)
    )
    application_id: str


def sidecar_path(rrd_path: Path) -> Path:
    """The sidecar of a recording: same name, suffix .npz."""
    return Path(rrd_path).with_suffix(".npz")


def partial_path(path: Path) -> Path:
    """A hidden, unique name beside `path` to write to before renaming it into place.

    Not `tempfile.mkstemp`: its files are private (mode 0600), and a run's recordings are for
    whoever may read the run directory.
    """
    return path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial")


def save_sidecar(
    path: Path,
    traces: Sequence[EpisodeTrace],
    scene_model: SceneModel,
    application_id: str,
) -> Path:
    """Write the traces' arrays to `path` atomically (a reader never sees half a file)."""
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT),
        "application_id": np.array(application_id),
        "urdf_path": np.array(str(scene_model.urdf_path)),
        "urdf_text": np.array(Path(scene_model.urdf_path).read_text()),
        "joint_names": np.array(list(scene_model.joint_names), dtype=str),
        "robot_base_position": np.asarray(scene_model.robot_base_position, dtype=np.float64),
        "task_shapes": np.array(shapes_to_json(scene_model.task_shapes)),
        "trace_count": np.array(len(traces)),
    }
    for index, trace in enumerate(traces):
        key = f"trace{index}"
        arrays[f"{key}.label"] = np.array(trace.label)
        arrays[f"{key}.teacher"] = np.array(trace.teacher)
        arrays[f"{key}.learned_reward"] = np.asarray(trace.learned_reward, dtype=np.float64)
        if trace.intent is not None:  # absent for a teacher with no per-step intent
            arrays[f"{key}.intent"] = np.asarray(trace.intent, dtype=np.float64)
        for name in _ARRAY_FIELDS:
            arrays[f"{key}.episode.{name}"] = np.asarray(getattr(trace.episode, name))
        arrays[f"{key}.episode.touching_links"] = np.array(json.dumps(trace.episode.touching_links))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = partial_path(path)
    try:
        with open(partial, "wb") as stream:
            np.savez_compressed(stream, **arrays)
        os.replace(partial, path)
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise
    return path


def load_sidecar(path: Path) -> SidecarContents:
    """Read a sidecar back. Raises UserError naming the file if it is unreadable or foreign."""
    try:
        with np.load(path, allow_pickle=False) as data:
            stored = {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise UserError(
            f"recording {path} cannot be read ({error}); delete it or record it again"
        ) from error
    if stored.get("format") is None or str(stored["format"]) != FORMAT:
        raise UserError(
            f"{path} is not a custom-behaviors recording sidecar (format "
            f"{str(stored.get('format', 'missing'))!r}, expected {FORMAT!r})"
        )
    traces = []
    for index in range(int(stored["trace_count"])):
        key = f"trace{index}"
        episode = EpisodeRecord(
            **{
                name: stored[f"{key}.episode.{name}"]
                for name in _ARRAY_FIELDS
                # Sidecars written before the contact geometry read as no contact measured.
                if name not in CONTACT_FIELDS or f"{key}.episode.{name}" in stored
            },
            touching_links=tuple(
                tuple(links) for links in json.loads(str(stored[f"{key}.episode.touching_links"]))
            ),
        )
        traces.append(
            EpisodeTrace(
                label=str(stored[f"{key}.label"]),
                teacher=str(stored[f"{key}.teacher"]),
                episode=episode,
                learned_reward=stored[f"{key}.learned_reward"],
                intent=stored.get(f"{key}.intent"),
            )
        )
    return SidecarContents(
        traces=tuple(traces),
        scene_model=SceneModel(
            urdf_path=_existing_urdf(str(stored["urdf_path"]), str(stored["urdf_text"])),
            joint_names=tuple(str(name) for name in stored["joint_names"]),
            robot_base_position=stored["robot_base_position"],
            # Sidecars written before tasks described their shapes draw the arm alone.
            task_shapes=shapes_from_json(str(stored["task_shapes"]))
            if "task_shapes" in stored
            else (),
        ),
        application_id=str(stored["application_id"]),
    )


def _existing_urdf(path: str, text: str) -> str:
    """`path` if it still holds `text`, else `text` written once to the temp directory."""
    if Path(path).is_file() and Path(path).read_text() == text:
        return path
    return text_file("recorded", text)
