"""Shared fixtures: the shipped devices, and where the shared data lives."""

import os
from pathlib import Path

import pytest

from tfgyro.device import load_device

# The project's shared data sit beside the repository (as CI lays them out); TFGYRO_SHARED overrides.
SHARED = Path(os.environ.get("TFGYRO_SHARED", Path(__file__).resolve().parents[2] / "shared"))


@pytest.fixture(scope="session")
def default_device():
    return load_device("default")


@pytest.fixture(scope="session")
def matched_device():
    return load_device("matched")
