"""custom-behaviors: teach a robot arm a task your way, from your scores of whole episodes."""

import gymnasium

__version__ = "0.1.0"

# Registering is cheap: gymnasium imports the env module only when the env is made. The id names
# the default pair (the Panda and PushButton); `gymnasium.make(id, robot=..., task=...)` swaps
# either.
if "custom_behaviors/PushButton-v0" not in gymnasium.registry:
    gymnasium.register(
        id="custom_behaviors/PushButton-v0",
        entry_point="custom_behaviors.env:RobotTaskEnv",
        kwargs={"robot": "panda", "task": "push_button"},
    )
