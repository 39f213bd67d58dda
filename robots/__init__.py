"""Robots for custom-behaviors (installed as custom_behaviors.robots), registered under the entry point group custom_behaviors.robots."""
