"""Batch rendering and bakes on Dask distributed: `cs.batch(job)` and `chiaroscuro batch JOBFILE`.

A job (batch/job.py: JSON, TOML or a dict) names a scene, cameras, recipes, sweeps, sizes and outputs, or a
bake; the driver (batch/run.py) splits it into tasks, which worker processes (batch/worker.py) run with one
Renderer and scene each, writing every frame atomically under the output folder with a manifest.

    import chiaroscuro as cs
    cs.batch({"scene": "spheres", "camera": {"turntable": {"frames": 24}}, "size": "256x256", "output": "spin"})
"""

from __future__ import annotations

import sys
import types

from .job import Job, load_job
from .run import BatchResult, run_batch

__all__ = ["BatchResult", "Job", "load_job", "run_batch"]


class _CallableModule(types.ModuleType):
    """`cs.batch(job, ...)` runs `run_batch`: the module is the function's name too (cs.batch.load_job, ...)."""

    def __call__(self, job, **options) -> BatchResult:
        return run_batch(job, **options)


sys.modules[__name__].__class__ = _CallableModule
