"""Batch work on motion corpora: the same job on many clips, in this process, on a local Dask
cluster (the default) or on an existing one.

>>> from manikin.batch import run_batch
>>> report = run_batch("positions", ["cmu/"], "out/", workers=2)
>>> report.ok, report.clips, report.frames_per_second

Jobs (``JOBS``): ``positions``, ``convert``, ``fit`` (retargeting to the H-Anim humanoid by
IK), ``stats`` (joint-angle ranges against human ranges of motion). The per-clip functions in
``manikin.batch.jobs`` are plain functions usable without Dask; ``fit_motion`` retargets one
``Motion``. See ``docs/batch.md``.
"""

from __future__ import annotations

from .._lazy import lazy_getattr

_EXPORTS = {
    "run_batch": "runner",
    "BatchReport": "runner",
    "collect_clips": "runner",
    "JOBS": "jobs",
    "run_clip": "jobs",
    "positions_clip": "jobs",
    "convert_clip": "jobs",
    "fit_clip": "jobs",
    "stats_clip": "jobs",
    "fit_motion": "fit",
    "FitResult": "fit",
    "NameMap": "namemap",
    "load_name_map": "namemap",
    "PRESETS": "namemap",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_getattr(__name__, _EXPORTS)


def __dir__():
    return __all__
