"""Shared fixtures: one env per test module (building the scene costs ~0.5 s)."""

from __future__ import annotations

import pytest

from custom_behaviors.env import PushButtonEnv


@pytest.fixture(scope="module")
def env() -> PushButtonEnv:
    environment = PushButtonEnv()
    yield environment
    environment.close()
