"""Built-in scripted teachers, one style per file, registered by entry point in pyproject.toml.

- `tip_vertical`: press the button with the fingertips, gripper pointing straight down.
- `side_press`: press it with the underside of the fingers, gripper parallel to the table.

Nothing is imported here: the registry imports only the teacher asked for.
"""
