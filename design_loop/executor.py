"""Where inner evaluations run: in-process (``serial``), a local process pool (``process``, the default) or Ray.

``executor.map(fn, jobs, on_result)`` runs ``fn(job)`` for every job and calls ``on_result(i, result, attempts)``
in the driver as each one finishes (the study writes it to the store at once, so a killed study loses at most
the evaluations in flight). A job whose worker process dies (killed, out of memory) is run again, up to
``max_retries`` times; after that it comes back as ``{"status": "failed", "reason": ...}`` and the study goes
on. ``fn`` itself must not raise (``design_loop.inner.run_inner_job`` catches and reports its errors).

The process pool uses the ``spawn`` start method (no forked torch / MuJoCo state) and keeps its workers, and
their caches of loaded policies and envs, for the whole study. Its workers die with the study process
(:func:`die_with_parent`: ``PR_SET_PDEATHSIG`` on Linux plus a watchdog thread), ignore Ctrl-C (the study process
stops them: ``close(kill=True)``) and never outlive it by more than about a second. Ray (``pip install
srl-gym[ray]``): a local instance with ``workers`` CPUs, or ``ray.init(address=...)`` for a cluster; one CPU per
task; a task whose worker died is resubmitted by the driver up to ``max_retries`` times, so the stored
``attempts`` is the real number of runs.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from srl_gym.errors import ConfigError

OnResult = Callable[[int, dict, int], None]


def _lost(job, reason: str) -> dict:
    key = getattr(job, "key", None)
    return {"key": key, "status": "failed", "reason": reason[:500], "score": None, "metrics": {}, "provenance": {},
            "wall_time": 0.0}


def die_with_parent(parent_pid: int, poll_s: float = 0.5) -> None:
    """Make this (worker) process end when ``parent_pid`` does: Linux's parent-death signal (SIGKILL, immediate)
    and a watchdog thread polling the parent pid (every platform); Ctrl-C is left to the parent, which stops
    its workers itself. Call first thing in a worker."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):  # blocked by the parent while it started us (sigint_blocked)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch():
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


@contextlib.contextmanager
def sigint_blocked():
    """Block SIGINT while worker processes are started: they inherit the blocked mask until
    :func:`die_with_parent` ignores it, so a Ctrl-C during their start-up prints no traceback from them. A Ctrl-C
    in this window reaches the parent when the block ends (pending, not lost)."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - Windows
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def kill_pool(pool) -> None:
    """Stop a ``ProcessPoolExecutor`` now: kill its workers (running tasks included) and shut it down."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        try:
            proc.kill()
        except (OSError, ValueError, AttributeError):
            pass
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        try:
            proc.join(5)
        except (OSError, ValueError, AssertionError, AttributeError):
            pass


def _init_worker(parent_pid: int | None = None) -> None:
    if parent_pid is not None:
        die_with_parent(parent_pid)
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass


class SerialExecutor:
    """Everything in the calling process (debugging, and the reference the parallel backends must match)."""

    name = "serial"
    workers = 1

    def map(self, fn, jobs: list, on_result: OnResult) -> None:
        for i, job in enumerate(jobs):
            on_result(i, fn(job), 1)

    def close(self, kill: bool = False) -> None:
        pass


class ProcessExecutor:
    """A local ``ProcessPoolExecutor`` (spawn) of ``workers`` processes; a broken pool is rebuilt and the jobs
    that were in flight are resubmitted (at most ``max_retries`` times each)."""

    name = "process"

    def __init__(self, workers: int = 2, max_retries: int = 2):
        self.workers, self.max_retries = int(workers), int(max_retries)
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("spawn"),
                                             initializer=_init_worker, initargs=(os.getpid(),))
        return self._pool

    def map(self, fn, jobs: list, on_result: OnResult) -> None:
        attempts = [0] * len(jobs)
        todo = list(range(len(jobs)))
        while todo:
            futures = {}
            with sigint_blocked():  # submit() starts the spawn workers
                pool = self._get_pool()
                for i in todo:
                    attempts[i] += 1
                    futures[pool.submit(fn, jobs[i])] = i
            todo = []
            pending = set(futures)
            broken = False
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = futures[fut]
                    try:
                        res = fut.result()
                    except BrokenProcessPool as exc:
                        broken = True
                        if attempts[i] <= self.max_retries:
                            todo.append(i)
                        else:
                            on_result(i, _lost(jobs[i], f"worker died {attempts[i]} times: {exc}"), attempts[i])
                        continue
                    on_result(i, res, attempts[i])
            if broken:
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
            todo.sort()

    def close(self, kill: bool = False) -> None:
        """Shut the pool down; ``kill=True`` (Ctrl-C, an error) kills the workers instead of waiting for them."""
        if self._pool is not None:
            if kill:
                kill_pool(self._pool)
            else:
                self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _apply(fn, job):
    """Ray task body: ``fn(job)`` (``ray.remote`` takes functions only, not partials)."""
    return fn(job)


class RayExecutor:
    """Ray tasks (one CPU each, ``max_retries`` re-runs when a worker dies)."""

    name = "ray"

    def __init__(self, workers: int = 2, max_retries: int = 2, address: str | None = None):
        try:
            import ray
        except ImportError as exc:
            raise ConfigError("execution.executor: ray needs Ray: pip install 'srl-gym[ray]'") from exc
        self.ray = ray
        self.workers, self.max_retries = int(workers), int(max_retries)
        self._owns = False
        if not ray.is_initialized():
            if address is None:
                # local workers import the same srl-gym as the driver (a source checkout included)
                root = str(Path(__file__).resolve().parents[1])
                path = os.pathsep.join([root, *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]])
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False,
                         runtime_env={"env_vars": {"PYTHONPATH": path, "MUJOCO_GL": os.environ.get("MUJOCO_GL",
                                                                                                  "egl")}})
            else:
                ray.init(address=address, log_to_driver=False)
            self._owns = True
        self._remote = None

    def map(self, fn, jobs: list, on_result: OnResult) -> None:
        ray = self.ray
        if self._remote is None:  # retries by the driver (below), which counts them
            self._remote = ray.remote(num_cpus=1, max_retries=0)(_apply)
        fn_ref = ray.put(fn)  # any picklable callable (functools.partial included), shipped once
        attempts = [1] * len(jobs)
        refs = {self._remote.remote(fn_ref, job): i for i, job in enumerate(jobs)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                i = refs.pop(ref)
                try:
                    res = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:  # fn raised (it should not): no retry
                    on_result(i, _lost(jobs[i], f"ray task raised {type(exc).__name__}: {exc}"), attempts[i])
                    continue
                except Exception as exc:  # noqa: BLE001 - the worker or its node died
                    if attempts[i] <= self.max_retries:
                        attempts[i] += 1
                        new = self._remote.remote(fn_ref, jobs[i])
                        refs[new] = i
                        pending.append(new)
                        continue
                    on_result(i, _lost(jobs[i], f"ray worker died {attempts[i]} times: {type(exc).__name__}: "
                                                f"{exc}"), attempts[i])
                    continue
                on_result(i, res, attempts[i])

    def close(self, kill: bool = False) -> None:
        if self._owns and self.ray.is_initialized():
            self.ray.shutdown()
        self._owns = False


def make_executor(kind: str, workers: int = 2, max_retries: int = 2, address: str | None = None):
    if kind == "serial":
        return SerialExecutor()
    if kind == "process":
        return ProcessExecutor(workers, max_retries)
    if kind == "ray":
        return RayExecutor(workers, max_retries, address)
    raise ConfigError(f"execution.executor = {kind!r} is not one of ['process', 'ray', 'serial']")
