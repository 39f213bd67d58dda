"""Tasks for custom-behaviors (installed as custom_behaviors.tasks), registered under the entry point group custom_behaviors.tasks."""
