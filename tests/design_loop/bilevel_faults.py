"""Fault injection for the bi-level executor tests: a job function whose worker process dies once."""

from __future__ import annotations

import os

from design_loop.inner import run_inner_job


def kill_once(job, marker: str):
    """The first call (over all processes) kills its own worker process; every later call runs the job."""
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return run_inner_job(job)
    os.close(fd)
    os._exit(1)  # the worker dies mid-task, as if killed


def fail_small_l1(job):
    """A job function that reports a failed training for designs with l1 < 0.3 (penalty path)."""
    if job.x[0] < 0.3:
        return {"key": job.key, "status": "failed", "reason": "injected: training diverged", "score": None,
                "metrics": {}, "provenance": {}, "wall_time": 0.0}
    return run_inner_job(job)


def always_fail(job):
    """A job function whose every evaluation fails (a broken setup: the study must stop, not optimise penalties)."""
    return {"key": job.key, "status": "failed", "reason": "injected: the setup is broken", "score": None,
            "metrics": {}, "provenance": {}, "wall_time": 0.0}
