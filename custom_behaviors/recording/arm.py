"""The 3D half of a recorded episode: the arm from its URDF, the table, the button, the TCP path.

Everything sits under `<root>/scene`, whose implicit frame `tf#<root>/scene` is the world frame
(metres, z up). The robot's links live in named frames `<root>/<link>` (the URDF tree's frame
prefix keeps several robots apart in one recording); one static transform ties the URDF's root
link to the world, the URDF's fixed joints come from `<root>/scene/tf_static`, and every
actuated joint gets one temporal transform per step on `<root>/scene/joints/<joint name>`.
All per-step data goes out as one `send_columns` call per entity.

Entities under `<root>/scene`:
- `robot/...`: the URDF's geometry (see `ROBOT_MESHES`), `joints/<name>`, `robot_base`, `tf_static`;
- the task's shapes (`Task.scene_shapes`), by their names: for PushButton `table`,
  `button/base` and `button/cap`; static, or one centre per step for a shape that moves;
- `tcp_path`: the whole TCP path, each segment coloured by the learned reward (viridis, the
  episode's lowest reward dark to its highest bright), static so the whole path shows at once;
- `tcp`: the TCP at the current step, in the same colour.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import rerun as rr

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.recording.scene_model import SceneModel, SceneShape

RobotMeshes = Literal["visual", "collision"]
# "visual": the URDF's rendered meshes, true to the look, ~7 MB per episode (COLLADA text).
# "collision": the hulls and boxes PyBullet collides with, ~0.2 MB per episode; the finger boxes
# are the very pads whose contacts the teachers judge.
ROBOT_MESHES: tuple[str, ...] = ("visual", "collision")

# Viridis at 0, 1/4, 1/2, 3/4, 1 (matplotlib's table): a colour scale readable in grey too.
_VIRIDIS = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=np.float64
)


def reward_colors(learned_reward: np.ndarray) -> np.ndarray:
    """(T, 3) uint8 RGB: viridis over the episode's range of learned reward (flat: mid colour)."""
    reward = np.asarray(learned_reward, dtype=np.float64)
    span = float(reward.max() - reward.min())
    unit = (reward - reward.min()) / span if span > 0 else np.full_like(reward, 0.5)
    stops = np.linspace(0.0, 1.0, len(_VIRIDIS))
    channels = [np.interp(unit, stops, _VIRIDIS[:, channel]) for channel in range(3)]
    return np.stack(channels, axis=1).astype(np.uint8)


def log_arm_scene(
    rec: rr.RecordingStream,
    root: str,
    episode: EpisodeRecord,
    learned_reward: np.ndarray,
    steps: np.ndarray,
    scene_model: SceneModel,
    robot_meshes: RobotMeshes,
) -> None:
    """Log the 3D scene of one episode under `<root>/scene` (see the module docstring)."""
    scene = f"{root}/scene"
    timeline = [rr.TimeColumn("step", sequence=steps)]
    rec.log(scene, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _log_robot(rec, root, episode, timeline, scene_model, robot_meshes)
    for shape in scene_model.task_shapes:
        _log_task_shape(rec, f"{scene}/{shape.name}", shape, episode, timeline)

    tcp = np.asarray(episode.ee_position, dtype=np.float64)
    colors = reward_colors(learned_reward)
    if len(tcp) > 1:  # segment i joins steps i and i+1, in the colour of the reward at step i+1
        segments = np.stack([tcp[:-1], tcp[1:]], axis=1)
        path = rr.LineStrips3D(segments, colors=colors[1:], radii=0.003)
        rec.log(f"{scene}/tcp_path", path, static=True)
    rec.send_columns(
        f"{scene}/tcp",
        indexes=timeline,
        columns=rr.Points3D.columns(positions=tcp, colors=colors, radii=np.full(len(tcp), 0.008)),
    )


def _log_robot(
    rec: rr.RecordingStream,
    root: str,
    episode: EpisodeRecord,
    timeline: list[rr.TimeColumn],
    scene_model: SceneModel,
    robot_meshes: RobotMeshes,
) -> None:
    """The URDF's geometry and fixed joints once, its actuated joints once per step."""
    urdf_path, joint_names = scene_model.urdf_path, scene_model.joint_names
    if robot_meshes not in ROBOT_MESHES:
        raise ValueError(f"robot_meshes must be one of {ROBOT_MESHES}, got {robot_meshes!r}")
    scene = f"{root}/scene"
    prefix = f"{root.strip('/')}/"
    # The tree's own entity prefix would become one escaped path part ("a\/b"), so the chunks
    # are moved under the scene here instead; its static transforms already go where asked.
    tree = rr.urdf.UrdfTree.from_file_path(
        urdf_path, frame_prefix=prefix, static_transform_entity_path=f"{scene}/tf_static"
    )
    unwanted = "collision" if robot_meshes == "visual" else "visual"
    own = f"/{tree.name}"

    def under_scene(chunk: rr.chunk.Chunk) -> rr.chunk.Chunk:
        path = chunk.entity_path
        if path == own or path.startswith(own + "/"):
            return chunk.with_entity_path(f"{scene}/robot{path[len(own) :]}")
        return chunk

    rec.send_chunks(tree.stream().drop(content=f"{own}/{unwanted}_geometries/**").map(under_scene))
    rec.log(
        f"{scene}/robot_base",
        rr.Transform3D(
            translation=np.asarray(scene_model.robot_base_position, dtype=np.float64),
            parent_frame=f"tf#{scene}",
            child_frame=f"{prefix}{tree.root_link().name}",
        ),
        static=True,
    )
    angles = np.asarray(episode.joint_positions, dtype=np.float64)
    if angles.shape != (len(episode), len(joint_names)):
        raise ValueError(
            f"the episode's joint_positions have shape {angles.shape}; expected ({len(episode)}, "
            f"{len(joint_names)}), one angle per step for each of {list(joint_names)}"
        )
    for column, name in enumerate(joint_names):
        joint = tree.get_joint_by_name(name)
        if joint is None:
            raise ValueError(f"joint {name!r} is not in {urdf_path} (robot {tree.name!r})")
        # clamp=False: draw what the simulator did, even a hair outside the URDF's limits.
        transforms = joint.compute_transform_columns(angles[:, column], clamp=False)
        rec.send_columns(f"{scene}/joints/{name}", indexes=timeline, columns=transforms)


def _log_task_shape(
    rec: rr.RecordingStream,
    entity: str,
    shape: SceneShape,
    episode: EpisodeRecord,
    timeline: list[rr.TimeColumn],
) -> None:
    """A task's box or cylinder: its look once; its centre once if it stays put in this episode
    (a button base sits where the episode put it), else once per step."""
    look = {"colors": [shape.rgb], "fill_mode": "solid"}
    if shape.kind == "box":
        archetype, sizes = rr.Boxes3D, {"half_sizes": [shape.size]}
    else:
        radius, length = shape.size
        archetype, sizes = rr.Cylinders3D, {"radii": [radius], "lengths": [length]}
    centers = shape.centers(episode)
    if np.all(centers == centers[0]):  # an episode has at least one step
        rec.log(entity, archetype(centers=[centers[0]], **sizes, **look), static=True)
        return
    rec.log(entity, archetype.from_fields(**sizes, **look), static=True)
    rec.send_columns(entity, indexes=timeline, columns=archetype.columns(centers=centers))
