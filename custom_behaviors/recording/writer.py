"""Rerun recordings of finished episodes: the learned per-step reward beside the teacher's intent.

After an evaluation the training loop builds traces (`custom_behaviors.recording.trace`) and
calls `record_episodes`; `custom-behaviors view` merges what it wrote (see
`custom_behaviors.recording.viewing`). Each trace lives under its own entity root
`/<recording name>/episode_<k>`, on the timeline "step" (step s: the state after the s-th
action, s = 1..T), so episodes under several teachers or at several stages of training sit side
by side in one recording:

- `<root>/plots/...` and `<root>/about`: the learned reward (affine fit to the intent) and the
  intent on one plot, press depth, contact kind (`custom_behaviors.recording.series`);
- `<root>/scene/...`: the arm, the task's shapes (for PushButton a table and a button) and the
  TCP path in 3D (`custom_behaviors.recording.arm`);
- a blueprint with the 3D view beside the plots, per trace (`custom_behaviors.recording.layout`).

Every per-step series goes out in one `send_columns` call once the episode has ended, so
recording costs milliseconds (two 100-step episodes: ~0.06 s), not a log call per step.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from custom_behaviors.recording.arm import RobotMeshes, log_arm_scene
from custom_behaviors.recording.layout import blueprint_for
from custom_behaviors.recording.scene_model import SceneModel, SceneShape
from custom_behaviors.recording.series import log_series
from custom_behaviors.recording.sidecar import partial_path, save_sidecar, sidecar_path
from custom_behaviors.recording.trace import EpisodeTrace, check_trace, trace_root


def send_traces(
    rec: rr.RecordingStream,
    name: str,
    traces: Sequence[tuple[str, EpisodeTrace]],
    scene_model: SceneModel,
    robot_meshes: RobotMeshes,
) -> None:
    """Name the recording, make the traces' blueprint active, and log every (root, trace)."""
    rec.send_recording_name(name)
    rec.send_blueprint(blueprint_for([(root, trace.label) for root, trace in traces]))
    for root, trace in traces:
        steps = np.arange(1, len(trace.episode) + 1)
        log_series(
            rec,
            root,
            trace.label,
            trace.teacher,
            trace.episode,
            trace.learned_reward,
            trace.intent,
            steps,
        )
        log_arm_scene(
            rec, root, trace.episode, trace.learned_reward, steps, scene_model, robot_meshes
        )


def write_recording(
    path: Path,
    traces: Sequence[tuple[str, EpisodeTrace]],
    scene_model: SceneModel,
    application_id: str,
    robot_meshes: RobotMeshes,
) -> Path:
    """Write (entity root, trace) pairs and their blueprint to the .rrd `path`, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = partial_path(path)
    rec = rr.RecordingStream(application_id)  # our own stream: never the process-global one
    try:
        rec.save(partial)
        send_traces(rec, path.stem, traces, scene_model, robot_meshes)
        rec.flush()
        rec.disconnect()  # the file's footer (its chunk manifest) is written when its sink closes
        os.replace(partial, path)
    except BaseException:
        rec.disconnect()
        Path(partial).unlink(missing_ok=True)
        raise
    return path


def record_episodes(
    path: Path,
    traces: Sequence[EpisodeTrace],
    urdf_path: str,
    joint_names: Sequence[str],
    application_id: str = "custom-behaviors",
    *,
    robot_base_position: Sequence[float] = (0.0, 0.0, 0.0),
    robot_meshes: RobotMeshes = "collision",
    task_shapes: Sequence[SceneShape] = (),
) -> Path:
    """Write one .rrd holding every trace (each under its own entity root), and a sidecar .npz.

    The sidecar (same name, .npz) holds the same arrays, so a later `view` can rebuild or merge
    recordings without re-running anything. It is written after the .rrd: its presence means
    the recording is complete.

    Args:
        path: the .rrd to write (e.g. RUN/recordings/eval_20000.rrd); its stem names the roots.
        traces: the episodes, each with its learned reward and the teacher's intent.
        urdf_path: the URDF the simulator loaded (mesh paths absolute).
        joint_names: URDF names of the joints in `episode.joint_positions`' columns.
        application_id: rerun application id (viewers group recordings by it).
        robot_base_position: where the URDF's root link sits, metres, world frame.
        robot_meshes: "collision" (default: ~0.35 MB an episode, fit to record at every
            evaluation) or "visual" (the rendered meshes, ~7 MB an episode).
        task_shapes: the task's bodies to draw (`Task.scene_shapes()`); none: the arm alone.
    Returns the .rrd path. Raises ValueError for traces without one finite value per step, or
    episodes without joint angles for `joint_names`.
    """
    if not traces:
        raise ValueError("record_episodes needs at least one trace")
    for trace in traces:
        check_trace(trace)
    path = Path(path)
    scene_model = SceneModel(
        str(urdf_path),
        tuple(joint_names),
        np.asarray(robot_base_position, dtype=np.float64),
        tuple(task_shapes),
    )
    rooted = [(trace_root(path.stem, index), trace) for index, trace in enumerate(traces)]
    write_recording(path, rooted, scene_model, application_id, robot_meshes)
    save_sidecar(sidecar_path(path), traces, scene_model, application_id)
    return path
