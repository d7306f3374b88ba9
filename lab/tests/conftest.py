"""Lab tests run from a checkout: ``python -m pytest lab/tests`` (not in CI).

The lab's modules (``lab/*.py``) and this checkout's ``src`` go on the path,
so the tests import ``retime``, ``feasibility`` and the footfall next to them.
"""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
for folder in (ROOT / "src", ROOT / "lab"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

import footfall  # noqa: E402


@pytest.fixture(scope="session")
def walk_plan():
    return footfall.plan("walk")


@pytest.fixture(scope="session")
def run_plan():
    return footfall.plan("run")


@pytest.fixture(scope="session")
def slow_walk():
    """The amble at 0.1 m/s with a 0.05 m stride: a walk rigid contact can deliver."""
    return footfall.plan("amble", speed=0.1, stride=0.05)
