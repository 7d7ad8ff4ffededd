"""Waiting for something a server or a browser does on its own threads."""

from __future__ import annotations

import time


def wait_for(predicate, timeout=60.0, what="condition"):
    """Poll ``predicate`` every 50 ms until it returns something true and return that, or fail
    after ``timeout`` seconds naming ``what``."""
    end = time.time() + timeout
    while time.time() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")
