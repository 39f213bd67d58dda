"""Tasks for custom-behaviors, registered under the entry point group custom_behaviors.tasks."""
