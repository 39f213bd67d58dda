"""Tasks for custom-behaviors (installed as custom_behaviors.tasks).

They are registered under the entry point group custom_behaviors.tasks.
"""
