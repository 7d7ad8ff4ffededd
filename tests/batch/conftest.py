"""Fixtures of the batch tests: a small corpus of real clips, and a real Dask cluster
(a scheduler and 2 workers) on 127.0.0.1."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.batch_corpus import Cluster, make_corpus


@pytest.fixture(scope="session")
def corpus(tmp_path_factory) -> Path:
    """24 clips of 12 to 14 frames from 3 real captures, plus one corrupt file."""
    return make_corpus(tmp_path_factory.mktemp("corpus") / "clips", repeats=8)


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    pytest.importorskip("distributed")
    cluster = Cluster(tmp_path_factory.mktemp("dask-logs"))
    try:
        cluster.add_worker("worker-1")
        cluster.add_worker("worker-2")
        yield cluster
    finally:
        cluster.close()
