"""Episode videos, drawn from stored observations in a render-only simulation.

Nothing is re-simulated: each frame puts the arm at the joint angles the observation recorded
(entries joint1..joint7), the button where it was (button_x/y/z) with its cap pushed down by
press_depth, and asks PyBullet's CPU TinyRenderer for a picture. So any stored trajectory can
be drawn again after a restart, and the training process never renders: the work runs in
worker processes (PyBullet holds the GIL while it draws; workers.py runs them), and the files
go to RUN/videos/.
"""

from __future__ import annotations

import copy
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from custom_behaviors.cached_files import text_file
from custom_behaviors.errors import UserError

WIDTH, HEIGHT = 320, 240  # pixels; multiples of 16, as H.264's macroblocks want
STRIDE = 2  # every 2nd control step: 12 frames a second of the 24 Hz episode, drawn twice as fast
FPS = 12  # so a 100-step episode plays for 4.2 s, its own length
CAMERA_TARGET = (0.42, 0.0, 0.22)  # metres, world: one view for every video, so they compare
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


def serve_jobs(robot: str, task: str) -> None:
    """A render worker's loop (workers.py starts it): one JSON job a line on stdin, one JSON
    reply a line on the original stdout; anything PyBullet's C code prints goes to stderr."""
    replies = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    try:
        _scene(robot, task)
        replies.write(json.dumps({"ready": True}) + "\n")
    except Exception as error:  # noqa: BLE001 - told to the parent, which shows it
        replies.write(json.dumps({"error": f"{type(error).__name__}: {error}"}) + "\n")
        return
    for line in sys.stdin:  # ends when the training process closes the pipe, or dies
        job = json.loads(line)
        try:
            seconds = render_video(np.load(job["states"]), job["out"], robot, task)
            replies.write(json.dumps({"name": job["name"], "seconds": seconds}) + "\n")
        except Exception as error:  # noqa: BLE001
            replies.write(json.dumps({"name": job["name"], "error": f"{error}"}) + "\n")
        finally:
            Path(job["states"]).unlink(missing_ok=True)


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


if __name__ == "__main__":
    serve_jobs(sys.argv[1], sys.argv[2])
