"""Rerun recordings of finished episodes: the learned per-step reward beside the teacher's intent.

The training loop calls `record_episodes` after an evaluation; `custom-behaviors view` merges
what it wrote (see `custom_behaviors.viewing`). Each trace lives under its own entity root
`/<recording name>/episode_<k>`, on the timeline "step" (step s: the state after the s-th
action, s = 1..T), so episodes under several teachers or several stages of training sit side
by side in one recording:

- `<root>/plots/reward/intent`: the teacher's per-step intent, in [0, 1];
- `<root>/plots/reward/learned_fit`: the learned reward r_theta put on the intent's scale by a
  least-squares affine fit over the episode (a * r + b ~ intent; a and b in `<root>/about`);
- `<root>/plots/press_depth`: how far the cap is pushed down, millimetres;
- `<root>/plots/contact`: contact kind, 0 none, 1 fingertip, 2 side, 3 both;
- `<root>/about`: a short Markdown note: label, teacher, the fit's a, b and correlation;
- `<root>/scene/...`: the arm, table, button and TCP path in 3D (`custom_behaviors.recording_arm`).

Every per-step series goes out in one `send_columns` call once the episode has ended, so
recording costs milliseconds, not a log call per step.
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import rerun as rr

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.recording_arm import RobotMeshes, log_arm_scene
from custom_behaviors.recording_layout import blueprint_for
from custom_behaviors.recording_sidecar import save_sidecar, sidecar_path

CONTACT_NONE, CONTACT_FINGERTIP, CONTACT_SIDE, CONTACT_BOTH = 0, 1, 2, 3
FIT_SERIES_NAME = "learned reward (affine fit to intent)"


@dataclass(frozen=True)
class EpisodeTrace:
    """One finished episode with the learned reward and the teacher's intent at each step."""

    label: str  # e.g. "eval 20000 steps / episode 3"
    teacher: str  # teacher name whose intent is shown
    episode: EpisodeRecord
    learned_reward: np.ndarray  # (T,) r_theta per step
    intent: np.ndarray  # (T,) teacher's per-step intent in [0, 1]


@dataclass(frozen=True)
class AffineFit:
    """intent ~ scale * learned_reward + offset, least squares over one episode."""

    scale: float
    offset: float
    correlation: float  # Pearson r of reward and intent; 0 when either is constant

    def apply(self, learned_reward: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(learned_reward, dtype=np.float64) + self.offset


def affine_fit(learned_reward: np.ndarray, intent: np.ndarray) -> AffineFit:
    """The least-squares a, b with a * learned_reward + b ~ intent.

    A constant reward carries no shape to fit: a = 0 and b = mean intent (the best constant).
    """
    reward = np.asarray(learned_reward, dtype=np.float64)
    target = np.asarray(intent, dtype=np.float64)
    reward_centred, target_centred = reward - reward.mean(), target - target.mean()
    reward_power, target_power = float(reward_centred @ reward_centred), float(target_centred @ target_centred)
    if reward_power <= 1e-12 * max(1.0, float(reward @ reward)):
        return AffineFit(scale=0.0, offset=float(target.mean()), correlation=0.0)
    scale = float(reward_centred @ target_centred) / reward_power
    correlation = float(reward_centred @ target_centred) / np.sqrt(reward_power * target_power) if target_power > 0 else 0.0
    return AffineFit(scale=scale, offset=float(target.mean() - scale * reward.mean()), correlation=correlation)


def contact_codes(episode: EpisodeRecord) -> np.ndarray:
    """(T,) contact kind per step: 0 none, 1 fingertip, 2 side, 3 both."""
    fingertip = np.asarray(episode.fingertip_contact, dtype=bool)
    side = np.asarray(episode.side_contact, dtype=bool)
    return fingertip * CONTACT_FINGERTIP + side * CONTACT_SIDE


def entity_part(name: str) -> str:
    """`name` as one plain entity-path part (letters, digits, '_', '-')."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", name).strip("_") or "recording"


def trace_root(recording_name: str, index: int) -> str:
    """The entity root of trace `index` of the recording called `recording_name`."""
    return f"/{entity_part(recording_name)}/episode_{index}"


def check_trace(trace: EpisodeTrace) -> None:
    """Raise ValueError if the trace's arrays do not give one finite value per step."""
    steps = len(trace.episode)
    for name in ("learned_reward", "intent"):
        values = np.asarray(getattr(trace, name))
        if values.shape != (steps,) or not np.all(np.isfinite(values)):
            raise ValueError(
                f"trace {trace.label!r}: {name} must hold one finite value per step, shape "
                f"({steps},); got shape {values.shape}"
            )


def log_traces(
    rec: rr.RecordingStream,
    traces: Sequence[tuple[str, EpisodeTrace]],
    urdf_path: str,
    joint_names: Sequence[str],
    robot_base_position: np.ndarray,
    robot_meshes: RobotMeshes,
) -> None:
    """Log every (entity root, trace) pair to `rec`: plots, note and 3D scene."""
    for root, trace in traces:
        steps = np.arange(1, len(trace.episode) + 1)
        fit = affine_fit(trace.learned_reward, trace.intent)
        _log_plots(rec, root, trace, steps, fit)
        log_arm_scene(
            rec, root, trace.episode, trace.learned_reward, steps, urdf_path, joint_names,
            robot_base_position, robot_meshes,
        )


def _log_plots(rec: rr.RecordingStream, root: str, trace: EpisodeTrace, steps: np.ndarray, fit: AffineFit) -> None:
    timeline = [rr.TimeColumn("step", sequence=steps)]
    series = {
        "reward/intent": (np.asarray(trace.intent, dtype=np.float64), f"intent ({trace.teacher})", (230, 120, 20)),
        "reward/learned_fit": (fit.apply(trace.learned_reward), FIT_SERIES_NAME, (31, 119, 180)),
        "press_depth": (1000.0 * np.asarray(trace.episode.press_depth, dtype=np.float64), "press depth (mm)", (120, 120, 120)),
        "contact": (contact_codes(trace.episode).astype(np.float64), "contact: 0 none, 1 fingertip, 2 side, 3 both", (44, 160, 44)),
    }
    for name, (values, title, color) in series.items():
        path = f"{root}/plots/{name}"
        # The contact kind is a category: hold it between steps instead of drawing ramps.
        interpolation = "StepAfter" if name == "contact" else None
        rec.log(path, rr.SeriesLines(names=title, colors=color, interpolation_mode=interpolation), static=True)
        rec.send_columns(path, indexes=timeline, columns=rr.Scalars.columns(scalars=values))
    rec.log(
        f"{root}/about",
        rr.TextDocument(
            f"### {trace.label}\n\n"
            f"- teacher: **{trace.teacher}**; {len(trace.episode)} steps; pressed: {trace.episode.success}\n"
            f"- *{FIT_SERIES_NAME}* = a * r_theta + b with a = {fit.scale:.4g}, b = {fit.offset:.4g} "
            f"(least squares over this episode); correlation of r_theta and intent: {fit.correlation:.3f}\n"
            f"- TCP path colour: learned reward r_theta, viridis from this episode's lowest (dark) "
            f"to highest (bright)\n"
            f"- contact: 0 none, 1 fingertip, 2 side of hand or fingers, 3 both\n",
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )


def write_recording(
    path: Path,
    traces: Sequence[tuple[str, EpisodeTrace]],
    urdf_path: str,
    joint_names: Sequence[str],
    application_id: str,
    robot_base_position: np.ndarray,
    robot_meshes: RobotMeshes,
) -> Path:
    """Write (entity root, trace) pairs and their blueprint to the .rrd `path`, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".rrd.partial")
    os.close(handle)
    rec = rr.RecordingStream(application_id)  # our own stream: never the process-global one
    try:
        rec.save(partial)
        send_traces(rec, path.stem, traces, urdf_path, joint_names, robot_base_position, robot_meshes)
        rec.flush()
        rec.disconnect()  # the file's footer (its chunk manifest) is written when its sink closes
        os.replace(partial, path)
    except BaseException:
        rec.disconnect()
        Path(partial).unlink(missing_ok=True)
        raise
    return path


def send_traces(
    rec: rr.RecordingStream,
    name: str,
    traces: Sequence[tuple[str, EpisodeTrace]],
    urdf_path: str,
    joint_names: Sequence[str],
    robot_base_position: np.ndarray,
    robot_meshes: RobotMeshes,
) -> None:
    """Name the recording, make the traces' blueprint active, and log the traces to `rec`."""
    rec.send_recording_name(name)
    rec.send_blueprint(blueprint_for([(root, trace.label) for root, trace in traces]))
    log_traces(rec, traces, urdf_path, joint_names, robot_base_position, robot_meshes)


def record_episodes(
    path: Path,
    traces: Sequence[EpisodeTrace],
    urdf_path: str,
    joint_names: Sequence[str],
    application_id: str = "custom-behaviors",
    *,
    robot_base_position: Sequence[float] = (0.0, 0.0, 0.0),
    robot_meshes: RobotMeshes = "collision",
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
        robot_meshes: "collision" (default: ~0.2 MB an episode, recorded at every evaluation)
            or "visual" (the rendered meshes, ~7 MB an episode).
    Returns the .rrd path.
    """
    if not traces:
        raise ValueError("record_episodes needs at least one trace")
    for trace in traces:
        check_trace(trace)
    path = Path(path)
    base = np.asarray(robot_base_position, dtype=np.float64)
    rooted = [(trace_root(path.stem, index), trace) for index, trace in enumerate(traces)]
    write_recording(path, rooted, urdf_path, joint_names, application_id, base, robot_meshes)
    save_sidecar(sidecar_path(path), traces, urdf_path, joint_names, base, application_id)
    return path
