"""Fixtures of the IK tests (the figures themselves live in ``ik_figures``)."""

from __future__ import annotations

import pytest
from helpers.ik_figures import humanoid


@pytest.fixture(scope="session")
def body():
    return humanoid()
