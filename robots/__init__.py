"""Robots for custom-behaviors (installed as custom_behaviors.robots).

They are registered under the entry point group custom_behaviors.robots.
"""
