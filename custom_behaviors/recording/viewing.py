"""`custom-behaviors view RUN`: every recorded evaluation of a run, merged into one recording.

The training loop writes RUN/recordings/eval_<env steps>.rrd and its sidecar .npz at every
evaluation (`custom_behaviors.recording.writer.record_episodes`). `view_run` rebuilds one
recording, RUN/recordings/view.rrd, from the sidecars, so nothing is re-run: each trace keeps
its entity root `/eval_<env steps>/episode_<k>`, and one blueprint lays them all out (a grid for
a few, tabs for more). Then it opens the native viewer ('spawn'), serves the web viewer
('serve'), or just leaves the file ('save').
"""

from __future__ import annotations

import os
import re
import sys
import threading
from pathlib import Path
from typing import Literal
from urllib.parse import quote

import rerun as rr

from custom_behaviors.errors import UserError
from custom_behaviors.recording.arm import RobotMeshes
from custom_behaviors.recording.sidecar import SidecarContents, load_sidecar
from custom_behaviors.recording.trace import EpisodeTrace, trace_root
from custom_behaviors.recording.writer import send_traces, write_recording

VIEW_NAME = "view"
# Visual meshes cost ~7 MB an episode; past this many episodes the view draws collision hulls.
VISUAL_MESH_LIMIT = 4
ViewMode = Literal["save", "spawn", "serve"]


def recordings_dir(run_dir: Path) -> Path:
    return Path(run_dir) / "recordings"


def _env_steps(path: Path) -> tuple[int, str]:
    """Sort key: eval_<steps> by its number, anything else after, by name."""
    match = re.fullmatch(r"eval_(\d+)", path.stem)
    return (int(match.group(1)), "") if match else (sys.maxsize, path.stem)


def recording_sidecars(run_dir: Path) -> list[Path]:
    """The sidecars of a run's recordings, oldest evaluation first (view.rrd's own left out).

    Raises UserError if `run_dir` is not a directory or holds no recordings yet.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(
            f"{run_dir} is not a run directory (no such folder); expected the folder "
            f"`custom-behaviors train` wrote, e.g. runs/<name>"
        )
    sidecars = sorted(
        (p for p in recordings_dir(run_dir).glob("*.npz") if p.stem != VIEW_NAME), key=_env_steps
    )
    if not sidecars:
        raise UserError(
            f"no recordings yet in {recordings_dir(run_dir)}: training writes one "
            f"(eval_<steps>.rrd with its .npz) at every evaluation; wait for the first "
            f"evaluation, or check the run directory"
        )
    return sidecars


def collect_traces(
    run_dir: Path, episode: int | None = None
) -> tuple[list[tuple[str, EpisodeTrace]], SidecarContents]:
    """Every recorded trace of a run as (entity root, trace), oldest evaluation first.

    `episode` keeps only episode index N of each recording (recordings with fewer episodes are
    left out). Returns the traces and the newest sidecar (its scene model, robot and task
    shapes, draws them all). Raises UserError if `run_dir` is not a run directory, has no
    recordings yet, or no recording has episode N.
    """
    sidecars = recording_sidecars(run_dir)
    if episode is not None and episode < 0:
        raise UserError(f"--episode must be an episode index >= 0, got {episode}")
    rooted: list[tuple[str, EpisodeTrace]] = []
    counts: dict[str, int] = {}
    contents = None
    for path in sidecars:
        contents = load_sidecar(path)
        counts[path.stem] = len(contents.traces)
        for index, trace in enumerate(contents.traces):
            if episode is None or index == episode:
                rooted.append((trace_root(path.stem, index), trace))
    if not rooted:
        listed = ", ".join(f"{name}: {count}" for name, count in counts.items())
        raise UserError(
            f"--episode {episode} is out of range: no recording has that many episodes "
            f"(episodes per recording, numbered from 0: {listed})"
        )
    assert contents is not None
    return rooted, contents


def has_display() -> bool:
    """Whether a native viewer window can open here (Linux needs X11 or Wayland)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view_run(
    run_dir: Path,
    episode: int | None = None,
    mode: ViewMode = "save",
    *,
    robot_meshes: RobotMeshes | Literal["auto"] = "auto",
    grpc_port: int | None = None,
    web_port: int | None = None,
    open_browser: bool = True,
    stop: threading.Event | None = None,
) -> Path:
    """Merge a run's recordings into RUN/recordings/view.rrd and show it.

    Args:
        run_dir: the run directory.
        episode: only episode index N of each recording; None for all.
        mode: 'save' writes the file only (open it with `rerun <path>`); 'spawn' also opens the
            native viewer on it; 'serve' also serves it to the web viewer, blocking until Ctrl-C
            (or until `stop` is set).
        robot_meshes: 'visual', 'collision', or 'auto' (visual up to VISUAL_MESH_LIMIT
            episodes, collision hulls beyond, to keep the file and the viewer light).
        grpc_port, web_port: ports for 'serve' (rerun's defaults 9876 and 9090).
        open_browser: for 'serve', open the web viewer in the default browser.
        stop: for 'serve', an event that ends serving when set (for callers that embed this).
    Returns the path of view.rrd. Raises UserError for a bad run directory, no recordings, an
    episode out of range, an unknown mode, or 'spawn' without a display.
    """
    if mode not in ("save", "spawn", "serve"):
        raise UserError(f"view mode must be 'save', 'spawn' or 'serve', got {mode!r}")
    if mode == "spawn" and not has_display():
        raise UserError(
            "no display for the native viewer (neither DISPLAY nor WAYLAND_DISPLAY is set); "
            "serve the web viewer instead (custom-behaviors view RUN --serve), or write the file "
            "(without --spawn) and open it with `rerun <file>` where there is a display"
        )
    traces, contents = collect_traces(run_dir, episode)
    meshes: RobotMeshes
    if robot_meshes == "auto":
        meshes = "visual" if len(traces) <= VISUAL_MESH_LIMIT else "collision"
    else:
        meshes = robot_meshes
    view_path = write_recording(
        recordings_dir(run_dir) / f"{VIEW_NAME}.rrd",
        traces,
        contents.scene_model,
        contents.application_id,
        meshes,
    )
    arguments = (traces, contents.scene_model, meshes)
    if mode == "save":
        return view_path
    live = rr.RecordingStream(contents.application_id)
    if mode == "spawn":
        live.spawn()  # blocks until the viewer listens
        send_traces(live, VIEW_NAME, *arguments)
        live.flush(timeout_sec=60.0)  # bounded: a viewer that died must not hang the CLI
        return view_path
    server_uri = live.serve_grpc(grpc_port=grpc_port)
    send_traces(live, VIEW_NAME, *arguments)
    live.flush()
    rr.serve_web_viewer(web_port=web_port, open_browser=open_browser, connect_to=server_uri)
    viewer = f"http://127.0.0.1:{web_port or 9090}/?url={quote(server_uri, safe='')}"
    print(f"serving {view_path}: open {viewer} (gRPC {server_uri}); Ctrl-C to stop", flush=True)
    stop = stop or threading.Event()
    try:
        # Short waits, so Ctrl-C lands between them. The servers live as long as `live` does.
        while not stop.wait(timeout=0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        live.disconnect()
    return view_path
