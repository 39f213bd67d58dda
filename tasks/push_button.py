"""PushButton: a table and a spring-loaded button whose cap must be pushed down.

The button is one body: a fixed cylindrical base and a cap on a prismatic joint along world z
with 12 mm of travel. A position motor with a capped force holds the cap at rest, so it
springs back when released. At each reset the button's centre is sampled uniformly on the
table in `region` (metres, world frame). Success: the cap is pushed more than
`SUCCESS_DEPTH` below its rest height.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from custom_behaviors.cached_files import text_file
from custom_behaviors.contracts import Task, ToolState
from custom_behaviors.recording.scene_model import SceneShape
from custom_behaviors.sim import Simulation

SUCCESS_DEPTH = 0.006  # metres: half the cap's travel, a press no resting touch reaches
TRAVEL = 0.012  # metres
# metres; the base is tall enough that a horizontal hand clears the table
BASE_RADIUS, BASE_HEIGHT = 0.035, 0.05
CAP_RADIUS, CAP_HEIGHT = 0.025, 0.02  # metres
TABLE_HALF_EXTENTS, TABLE_CENTER = (0.6, 0.6, 0.02), (0.4, 0.0, -0.02)  # metres; top at z = 0
SPRING_FORCE = 4.0  # newtons: the most the return spring pushes with, about a real push button's
CAP_LINK = 0  # the cap is the body's only link

# A URDF, not createMultiBody, because only the URDF loader gives a prismatic joint its limits.
_BUTTON_URDF = f"""<?xml version="1.0"?>
<robot name="push_button">
  <link name="base">
    <inertial>
      <mass value="1"/>
      <inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 {BASE_HEIGHT / 2}"/>
      <geometry><cylinder radius="{BASE_RADIUS}" length="{BASE_HEIGHT}"/></geometry>
      <material name="grey"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 {BASE_HEIGHT / 2}"/>
      <geometry><cylinder radius="{BASE_RADIUS}" length="{BASE_HEIGHT}"/></geometry>
    </collision>
  </link>
  <link name="cap">
    <inertial>
      <mass value="0.02"/>
      <inertia ixx="4e-6" iyy="4e-6" izz="6e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="{CAP_RADIUS}" length="{CAP_HEIGHT}"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <geometry><cylinder radius="{CAP_RADIUS}" length="{CAP_HEIGHT}"/></geometry>
    </collision>
  </link>
  <joint name="cap_travel" type="prismatic">
    <parent link="base"/><child link="cap"/>
    <origin xyz="0 0 {BASE_HEIGHT + TRAVEL + CAP_HEIGHT / 2}"/><axis xyz="0 0 1"/>
    <limit lower="{-TRAVEL}" upper="0" effort="10000" velocity="1"/>
  </joint>
</robot>
"""


def _button_urdf_path() -> str:
    """The button's URDF as a file (PyBullet loads from a path)."""
    return text_file("button", _BUTTON_URDF)


class PushButton(Task):
    """Press the button's cap. `region` is ((x_low, y_low), (x_high, y_high)), metres, world."""

    def __init__(
        self, region: tuple[tuple[float, float], tuple[float, float]] = ((0.45, -0.15), (0.6, 0.15))
    ) -> None:
        self.region_low, self.region_high = (np.asarray(corner, dtype=float) for corner in region)
        self.observation_labels = (
            "button_x",
            "button_y",
            "button_z",  # cap top centre at rest, metres, world
            "press_depth",  # metres
            "button_from_fingertip_x",
            "button_from_fingertip_y",
            "button_from_fingertip_z",  # metres
        )
        self._center = (self.region_low + self.region_high) / 2

    def load(self, sim: Simulation) -> None:
        self.sim = sim
        client = sim.client
        sim.create_box(
            "table", half_extents=TABLE_HALF_EXTENTS, position=TABLE_CENTER, rgba=(0.8, 0.7, 0.6, 1)
        )
        body = sim.load_urdf("button", _button_urdf_path(), [*self._center, 0.0], fixed=True)
        client.setJointMotorControl2(
            body, CAP_LINK, client.POSITION_CONTROL, targetPosition=0.0, force=SPRING_FORCE
        )
        self._center_xy = self._center.copy()

    def reset(self, rng: np.random.Generator) -> None:
        self._center_xy = rng.uniform(self.region_low, self.region_high)
        client = self.sim.client
        client.resetBasePositionAndOrientation(
            self.sim.bodies["button"], [*self._center_xy, 0.0], [0, 0, 0, 1]
        )
        client.resetJointState(self.sim.bodies["button"], CAP_LINK, 0.0)
        # restoreState does not restore motor settings; re-arm the return spring.
        client.setJointMotorControl2(
            self.sim.bodies["button"],
            CAP_LINK,
            client.POSITION_CONTROL,
            targetPosition=0.0,
            force=SPRING_FORCE,
        )

    @property
    def button_position(self) -> np.ndarray:
        """Centre of the cap's top face at rest, metres, world frame."""
        return np.array([*self._center_xy, BASE_HEIGHT + TRAVEL + CAP_HEIGHT])

    @property
    def press_depth(self) -> float:
        """How far the cap is pushed below rest, metres, in [0, TRAVEL].

        PyBullet's joint limit is soft: a Panda pushing with its full joint torques drives the cap
        a few millimetres past it. Reading the stop as the stop keeps depth a property of the
        button, not of how hard the arm pushes.
        """
        position = self.sim.client.getJointState(self.sim.bodies["button"], CAP_LINK)[0]
        return min(TRAVEL, max(0.0, -float(position)))

    def observe(self, tool: ToolState) -> np.ndarray:
        button = self.button_position
        return np.concatenate([button, [self.press_depth], button - tool.fingertip_position])

    @property
    def contact_target(self) -> tuple[str, int]:
        return "button", CAP_LINK

    def is_success(self) -> bool:
        return self.press_depth > SUCCESS_DEPTH

    def scene_shapes(self) -> tuple[SceneShape, ...]:
        """The table, and the button placed by each episode's `button_position` (its cap's top
        at rest), its cap moving down by `press_depth`."""
        cap_top_above_base = BASE_HEIGHT + TRAVEL + CAP_HEIGHT
        return (
            SceneShape("table", "box", TABLE_HALF_EXTENTS, TABLE_CENTER, (204, 178, 153)),
            SceneShape(
                "button/base",
                "cylinder",
                (BASE_RADIUS, BASE_HEIGHT),
                (0.0, 0.0, BASE_HEIGHT / 2 - cap_top_above_base),
                (77, 77, 77),
                anchor="button_position",
            ),
            SceneShape(
                "button/cap",
                "cylinder",
                (CAP_RADIUS, CAP_HEIGHT),
                (0.0, 0.0, -CAP_HEIGHT / 2),
                (217, 26, 26),
                anchor="button_position",
                sink="press_depth",
            ),
        )

    def info(self) -> dict[str, Any]:
        depth = self.press_depth
        return {
            "button_position": self.button_position,
            "press_depth": depth,
            "is_success": depth > SUCCESS_DEPTH,
        }
