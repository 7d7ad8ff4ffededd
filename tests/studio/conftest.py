"""Fixtures of the studio tests (helpers that are not fixtures live in ``tests/helpers``)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def browser(chromium):
    """The session's one Chromium (``tests/conftest.py``); each test opens its own contexts."""
    return chromium


@pytest.fixture(scope="module")
def studio():
    """A studio serving the family (``helpers.studio_figures.family_state``) on a free port, one
    per module; modules that need other options define their own ``studio``."""
    from helpers.studio_figures import family_state

    from manikin.studio.app import Studio

    s = Studio(family_state(), port=0).start()
    yield s
    s.stop()
