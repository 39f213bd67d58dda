"""Episode videos, drawn from stored observations in a render-only simulation.

Nothing is re-simulated: each frame puts the arm at the joint angles the observation recorded
(entries joint1..joint7), the button where it was (button_x/y/z) with its cap pushed down by
press_depth, and asks PyBullet's CPU TinyRenderer for a picture. So any stored trajectory can
be drawn again after a restart, and the training process never renders: the work runs in
worker processes (PyBullet holds the GIL while it draws), and the files go to RUN/videos/.
"""

from __future__ import annotations

import concurrent.futures
import copy
import multiprocessing
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from custom_behaviors.cached_files import text_file
from custom_behaviors.errors import UserError

WIDTH, HEIGHT = 320, 240  # pixels; multiples of 16, as H.264's macroblocks want
STRIDE = 2  # every 2nd control step: 12 frames a second of the 24 Hz episode, drawn twice as fast
FPS = 12  # so a 100-step episode plays for 4.2 s, its own length
CAMERA_TARGET = (0.42, 0.0, 0.22)  # metres, world: one view for every video, so they compare
WORKERS = 2  # the machines here have 2 cores; training waits while a round renders
# So a person tells the hand's side from its fingertips: links named so are drawn in colour.
LINK_COLOURS = {"finger": (0.95, 0.55, 0.1, 1.0), "hand": (0.25, 0.25, 0.3, 1.0)}
ARM_COLOUR = (0.85, 0.85, 0.85, 1.0)

_scenes: dict[tuple[str, str], _Scene] = {}  # per worker process, built once


def light_urdf(path: str) -> str:
    """The URDF at `path` with each link drawn by its collision geometry, as a file path.

    TinyRenderer draws the Panda's visual meshes in ~50 ms a frame and its collision meshes in
    ~6 ms (measured here): a round's videos come 9x sooner, and the shapes are the same.
    """
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.fromstring(Path(path).read_text())
    for link in root.iter("link"):
        visual, collision = link.find("visual"), link.find("collision")
        if visual is None or collision is None:
            continue
        for tag in ("origin", "geometry"):
            if visual.find(tag) is not None:
                visual.remove(visual.find(tag))
            if collision.find(tag) is not None:
                visual.append(copy.deepcopy(collision.find(tag)))
    return text_file(f"{root.get('name', 'robot')}_render", ElementTree.tostring(root, "unicode"))


class _Scene:
    """A robot and a task loaded into a DIRECT PyBullet world, posed by hand, never stepped."""

    def __init__(self, robot: str, task: str) -> None:
        from custom_behaviors.env import RobotTaskEnv  # in the worker only: loads PyBullet

        self.env = RobotTaskEnv(robot=robot, task=task)
        self.sim = self.env.sim
        self.labels = tuple(self.env.observation_labels)
        names = tuple(self.env.robot.joint_names)
        body = next(b for b in self.sim.bodies if set(names) <= set(self.sim.joint_indices(b)))
        client, old = self.sim.client, self.sim.bodies.pop(body)
        position, orientation = client.getBasePositionAndOrientation(old)
        client.removeBody(old)  # the same robot, in its light meshes
        self.robot_body = client.loadURDF(
            light_urdf(self.env.robot.urdf_path()), position, orientation, useFixedBase=True
        )
        self.sim.add_body(body, self.robot_body)
        for link_name, link in self.sim.link_indices(body).items():
            colour = next((c for key, c in LINK_COLOURS.items() if key in link_name), ARM_COLOUR)
            client.changeVisualShape(self.robot_body, link, rgbaColor=colour)
        self.arm = [self.sim.joint_indices(body)[name] for name in names]
        button, self.cap_link = self.env.task.contact_target
        self.button_body = self.sim.bodies[button]
        self.columns = {label: i for i, label in enumerate(self.labels)}
        from custom_behaviors.tasks import push_button as pb  # button_z is the cap's top at rest

        self.cap_top_above_base = pb.BASE_HEIGHT + pb.TRAVEL + pb.CAP_HEIGHT

    def frame(self, row: np.ndarray) -> np.ndarray:
        client, at = self.sim.client, self.columns
        for index, joint in enumerate(self.arm):
            client.resetJointState(self.robot_body, joint, float(row[at[f"joint{index + 1}"]]))
        x, y, z = (float(row[at[f"button_{axis}"]]) for axis in "xyz")
        base = [x, y, z - self.cap_top_above_base]
        client.resetBasePositionAndOrientation(self.button_body, base, [0, 0, 0, 1])
        client.resetJointState(self.button_body, self.cap_link, -float(row[at["press_depth"]]))
        return self.sim.render(WIDTH, HEIGHT, CAMERA_TARGET)


def _scene(robot: str, task: str) -> _Scene:
    if (robot, task) not in _scenes:
        _scenes[(robot, task)] = _Scene(robot, task)
    return _scenes[(robot, task)]


def warm_up(robot: str, task: str) -> None:
    """Load the scene in a worker before the first video is asked for (about a second)."""
    _scene(robot, task)


def render_video(states: np.ndarray, path: str, robot: str, task: str) -> float:
    """Draw one stored trajectory (T, obs_dim) to an H.264 mp4 at `path`; returns seconds spent.

    The file appears whole or not at all (written beside it, then renamed), so the page never
    serves half a video.
    """
    import imageio.v2 as imageio  # with imageio-ffmpeg's own ffmpeg: nothing to install

    started = time.perf_counter()
    scene = _scene(robot, task)
    if states.ndim != 2 or states.shape[1] != len(scene.labels):
        raise ValueError(
            f"states of shape {states.shape} do not fit {robot}/{task}'s {len(scene.labels)} "
            "observation entries"
        )
    target = Path(path)
    partial = target.with_name(f".{target.stem}.partial.mp4")
    writer = imageio.get_writer(
        partial,
        fps=FPS,
        codec="libx264",
        pixelformat="yuv420p",  # the one browsers play
        macro_block_size=16,
        ffmpeg_log_level="error",
        output_params=["-preset", "veryfast", "-movflags", "+faststart"],
    )
    with writer:
        for row in states[::STRIDE]:
            writer.append_data(scene.frame(row))
    os.replace(partial, target)
    return time.perf_counter() - started


class Renderer:
    """Worker processes that draw videos into one folder; `submit` returns at once.

    `done(name, seconds)` is called (from a pool thread) when a video is written, with the
    seconds from `submit` to the file being there: the wait a person sees.
    """

    def __init__(self, folder: Path, robot: str, task: str) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.robot, self.task = robot, task
        # spawn, not fork: the training process holds torch's and the page server's threads.
        self._pool = concurrent.futures.ProcessPoolExecutor(
            WORKERS, mp_context=multiprocessing.get_context("spawn")
        )
        self._pending: dict[str, concurrent.futures.Future[float]] = {}
        for _ in range(WORKERS):
            self._pool.submit(warm_up, robot, task)

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.mp4"

    def ready(self, name: str) -> bool:
        return self.path(name).is_file()

    def submit(
        self, name: str, states: np.ndarray, done: Callable[[str, float], None] | None = None
    ) -> None:
        """Draw `states` to RUN/videos/NAME.mp4 unless it is there or already on its way."""
        if self.ready(name):
            if done is not None:
                done(name, 0.0)  # drawn before (e.g. before a restart): no wait
            return
        if name in self._pending:
            return
        asked = time.perf_counter()
        future = self._pool.submit(
            render_video, np.asarray(states), str(self.path(name)), self.robot, self.task
        )
        self._pending[name] = future

        def finished(result: concurrent.futures.Future[float]) -> None:
            if result.exception() is None:  # a failed one stays, for `error` to tell
                self._pending.pop(name, None)
                if done is not None:
                    done(name, time.perf_counter() - asked)

        future.add_done_callback(finished)

    def error(self, name: str) -> str | None:
        """Why the video `name` could not be drawn, if it failed (its future is kept)."""
        future = self._pending.get(name)
        if future is not None and future.done() and future.exception() is not None:
            return f"{type(future.exception()).__name__}: {future.exception()}"
        return None

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


def check_video_support() -> None:
    """Raise UserError with the install line if the video encoder is missing."""
    try:
        import imageio.v2  # noqa: F401
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as error:
        raise UserError(
            f"the scoring page draws videos with imageio and imageio-ffmpeg ({error}); "
            "install them: pip install imageio imageio-ffmpeg"
        ) from None
