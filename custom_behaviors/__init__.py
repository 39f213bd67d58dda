"""custom-behaviors: teach a robot arm a task your way, from your scores of whole episodes."""

__version__ = "0.1.0"
