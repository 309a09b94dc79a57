"""SQLite study store (stdlib ``sqlite3``): one file per study, every evaluation a row, resumable.

Tables:
- ``meta``: format marker, schema version, creation time;
- ``runs``: one row per (study, algorithm, variant, seed) with its config and package versions;
- ``evaluations``: one row per evaluated point: run, evaluation index, iteration, ask/tell round,
  x, objectives (float64 bytes), cost, status, wall time;
- ``iterations``: one row per completed iteration: best cost, best x, evaluations so far, wall time.

- ``inner_evals`` (bi-level studies): one row per inner evaluation keyed by (design, task, mode, seeds,
  budgets, policy hash): status and reason, learned score, metrics and provenance (policy path, model hash,
  budgets, package versions) as JSON, attempts, wall time;
- ``artifacts``: trained policies shared by many evaluations (the design-conditioned policy per task).

The last two tables are additive: they are created when a store is opened, so stores of schema 1 written
before them stay readable.

Every ask/tell round is written in one transaction, so a study killed at any moment (even SIGKILL)
holds only complete rounds. Resuming replays the optimiser with the same seed and feeds it the stored
results instead of re-evaluating (deterministic optimisers ask for the same points), then continues:
the final result equals an uninterrupted run and no row is written twice.
Opening a file that is not an srl-gym study raises :class:`StoreError` and leaves the file untouched.

Reliability (docs/bilevel.md, "Reliability"):
- one writer per store: a writer holds an exclusive lock on ``STORE.lock`` (``flock``; the file names the holder's
  pid, host and command). A second writer is refused with one line naming the holder; the kernel releases the lock
  of a killed process, so a stale lock file is taken over (``stale_lock`` says whose it was). Worker processes of
  the holder open the store with ``worker_of=<holder pid>`` and refuse to write once that process is gone;
- ``PRAGMA quick_check`` must answer ``ok``, or the store is refused untouched;
- ``readonly=True`` opens for reading only (``report``): no lock, no write, works on read-only files and folders;
  a writer on a read-only file or folder is refused with one line before anything is read or replayed.
"""

from __future__ import annotations

import functools
import json
import os
import socket
import sqlite3
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no advisory lock (documented)
    fcntl = None

import numpy as np

from srl_gym.errors import SRLGymError

FORMAT = "srl-gym-study"
SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE runs (
    run_id INTEGER PRIMARY KEY AUTOINCREMENT,
    study TEXT NOT NULL, algorithm TEXT NOT NULL, variant TEXT NOT NULL, seed INTEGER NOT NULL,
    config TEXT NOT NULL, versions TEXT NOT NULL, status TEXT NOT NULL,
    created REAL NOT NULL, finished REAL,
    UNIQUE (study, algorithm, variant, seed)
);
CREATE TABLE evaluations (
    run_id INTEGER NOT NULL REFERENCES runs(run_id), eval_index INTEGER NOT NULL,
    iteration INTEGER NOT NULL, round INTEGER NOT NULL,
    x BLOB NOT NULL, objectives BLOB, cost REAL, status TEXT NOT NULL, wall_time REAL NOT NULL,
    PRIMARY KEY (run_id, eval_index)
) WITHOUT ROWID;
CREATE TABLE iterations (
    run_id INTEGER NOT NULL REFERENCES runs(run_id), iteration INTEGER NOT NULL,
    best_cost REAL, best_x BLOB, n_evals INTEGER NOT NULL, wall_time REAL NOT NULL,
    PRIMARY KEY (run_id, iteration)
) WITHOUT ROWID;
"""

_INNER_SCHEMA = """
CREATE TABLE IF NOT EXISTS inner_evals (
    key TEXT PRIMARY KEY, study TEXT NOT NULL, task TEXT NOT NULL, mode TEXT NOT NULL, x BLOB NOT NULL,
    job TEXT NOT NULL, status TEXT NOT NULL, reason TEXT NOT NULL, score REAL, metrics TEXT NOT NULL,
    provenance TEXT NOT NULL, attempts INTEGER NOT NULL, wall_time REAL NOT NULL, created REAL NOT NULL
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS artifacts (
    key TEXT PRIMARY KEY, kind TEXT NOT NULL, path TEXT NOT NULL, sha256 TEXT NOT NULL, info TEXT NOT NULL,
    created REAL NOT NULL
) WITHOUT ROWID;
"""


class StoreError(SRLGymError):
    """The study file is missing, corrupt, foreign, locked, read-only or from an incompatible version.

    ``usage`` marks errors of the command line (a wrong path: exit code 2) as opposed to failures (exit code 1)."""

    def __init__(self, msg: str, usage: bool = False):
        super().__init__(msg)
        self.usage = usage


class StoreLockedError(StoreError):
    """Another process holds the store's writer lock."""


# ---------------------------------------------------------------------------------------------- the writer lock
def _pid_alive(pid: int) -> bool:
    """True if ``pid`` runs on this host (a zombie counts as ended)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _openers(path: Path) -> list[int]:
    """Pids of the processes on this host with ``path`` open (Linux ``/proc``; empty elsewhere)."""
    target, out = str(path.resolve()), []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            if any(os.readlink(f).removesuffix(" (deleted)") == target for f in (d / "fd").iterdir()):
                out.append(int(d.name))
        except OSError:
            continue
    return sorted(out)


def _command() -> str:
    """This process's command line, short (``python -m design_loop.run --config ...``)."""
    if not sys.argv or not sys.argv[0]:
        return "python"
    prog = Path(sys.argv[0])
    head = f"python -m {prog.parent.name}.{prog.stem}" if prog.parent.name == "design_loop" else prog.name
    return " ".join([head, *sys.argv[1:]])[:300]


def _describe(holder: dict) -> str:
    return (f"pid {holder.get('pid')} on {holder.get('host')} ({holder.get('command') or 'unknown command'}, "
            f"since {holder.get('started')})")


class WriterLock:
    """Exclusive ``flock`` on ``<store>.lock``; the file holds the holder's pid, host, command and start time.

    The lock file is removed on release; one left behind by a killed process is stale (its ``flock`` died with
    the process) and is taken over, ``previous`` holding what it said."""

    def __init__(self, store_path: str | os.PathLike):
        self.path = Path(str(store_path) + ".lock")
        self.fd: int | None = None
        self.previous: dict | None = None

    @staticmethod
    def _read(fd: int) -> dict | None:
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            text = os.read(fd, 4096).decode(errors="replace").strip()
            return json.loads(text) if text else None
        except (OSError, ValueError):
            return None

    def acquire(self, leftover_wait_s: float = 10.0) -> WriterLock:
        deadline = time.monotonic() + leftover_wait_s
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            if fcntl is None:  # pragma: no cover
                break
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = self._read(fd) or {}
                os.close(fd)
                here = holder.get("host") == socket.gethostname()
                pid = holder.get("pid")
                if here and isinstance(pid, int) and not _pid_alive(pid):
                    if time.monotonic() < deadline:  # its worker processes are still exiting
                        time.sleep(0.2)
                        continue
                    left = _openers(self.path)
                    raise StoreLockedError(
                        f"{self.path.with_suffix('')} is locked by processes left by {_describe(holder)}, which is "
                        f"no longer running; stop them (kill {' '.join(map(str, left)) or '...'}) and "
                        f"rerun") from None
                raise StoreLockedError(
                    f"{self.path.with_suffix('')} is in use by another writer: {_describe(holder)}; two writers "
                    f"would duplicate work. Wait for it to finish, stop it, or use another --out folder") from None
            try:  # the previous holder may have removed the file between our open and our flock
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self.previous = self._read(fd)
        me = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.strftime("%Y-%m-%d %H:%M:%S"),
              "command": _command()}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        if fcntl is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)
        self.fd = None


#: Locks this process holds, by store path: [lock, number of open writers, owner pid] (writers in one process share).
_HELD: dict[str, list] = {}


def _acquire_shared(path: Path) -> WriterLock:
    key = os.path.realpath(path)
    held = _HELD.get(key)
    if held is not None and held[2] == os.getpid():
        held[1] += 1
        return held[0]
    lock = WriterLock(path).acquire()
    _HELD[key] = [lock, 1, os.getpid()]
    return lock


def _release_shared(path: Path) -> None:
    key = os.path.realpath(path)
    held = _HELD.get(key)
    if held is None or held[2] != os.getpid():
        return
    held[1] -= 1
    if held[1] == 0:
        held[0].release()
        del _HELD[key]


def _check_lock_held_by(path: Path, pid: int) -> None:
    """A worker's check that ``pid`` (its parent) holds the writer lock of ``path``."""
    lock_path = Path(str(path) + ".lock")
    try:
        fd = os.open(lock_path, os.O_RDWR)
    except FileNotFoundError:
        raise StoreError(f"{path}: no writer lock is held (expected one of pid {pid}); this worker does not "
                         f"write") from None
    try:
        holder = WriterLock._read(fd) or {}
        held = True
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                held = False
                fcntl.flock(fd, fcntl.LOCK_UN)
            except BlockingIOError:
                pass
    finally:
        os.close(fd)
    if not held or holder.get("pid") != pid:
        raise StoreError(f"{path}: the writer lock is not held by pid {pid} (lock file says "
                         f"{holder.get('pid')!r}); this worker does not write")


def _guard(method):
    """SQLite (and decoding) errors of a store method become one-line :class:`StoreError`\\ s naming the file."""

    @functools.wraps(method)
    def wrapped(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except (sqlite3.Error, ValueError) as exc:
            raise StoreError(f"{self.path}: {type(exc).__name__}: {' '.join(str(exc).split())[:300]} (in "
                             f"{method.__name__}; the store may be damaged or locked by another program; the "
                             f"failed operation changed nothing)") from exc

    return wrapped


def package_versions() -> dict[str, str]:
    """Versions of the packages a result depends on (provenance; `srl_gym.runs.package_versions`)."""
    from srl_gym.runs import package_versions as versions

    return versions()


def code_revision_counts(rows) -> dict[str, int]:
    """How many of the stored learned-side evaluations ``rows`` (`StudyStore.inner_rows`) each srl-gym code revision
    computed (``"not recorded"`` for rows written before revisions were recorded); static rows are left out."""
    out: dict[str, int] = {}
    for r in rows:
        if r["mode"] != "static":
            rev = (r["provenance"].get("versions") or {}).get("srl-gym revision", "not recorded")
            out[rev] = out.get(rev, 0) + 1
    return out


@dataclass(frozen=True)
class StoredEval:
    x: np.ndarray
    cost: float
    objectives: np.ndarray | None
    status: str


def _dumps(a) -> bytes | None:
    """Vectors are stored as little-endian float64 bytes: exact and compact."""
    return None if a is None else np.asarray(a, dtype="<f8").tobytes()


def _loads(b: bytes | None) -> np.ndarray | None:
    return None if b is None else np.frombuffer(b, dtype="<f8").astype(float)


class StudyStore:
    """One study file. Writers are exclusive (``STORE.lock``), readers (``readonly=True``) run beside them (WAL).

    ``worker_of=pid``: a worker process writing under the lock its parent ``pid`` holds; it refuses every write
    once that parent is gone (it was killed: the worker must not write after it)."""

    def __init__(self, path: str | os.PathLike, create: bool = True, readonly: bool = False,
                 worker_of: int | None = None):
        self.path = Path(path)
        self.readonly, self.worker_of = bool(readonly), worker_of
        self.stale_lock: dict | None = None
        self._locked = False
        self.conn = None
        if self.path.is_dir():
            raise StoreError(f"{self.path} is a folder, not a study file (give {self.path / 'study.sqlite'})",
                             usage=True)
        exists = self.path.exists() and self.path.stat().st_size > 0
        if not self.path.exists() and (not create or readonly):
            raise StoreError(f"study file {self.path} does not exist", usage=True)
        if self.path.exists() and not exists and (not create or readonly):
            raise StoreError(f"{self.path} is an empty file (0 bytes), not a study store; it was left untouched",
                             usage=True)
        if exists:
            self._check_header()
        if readonly:
            self._open_readonly()
            return
        self._check_writable()
        if worker_of is not None:
            _check_lock_held_by(self.path, int(worker_of))
        else:
            lock = _acquire_shared(self.path)
            self._locked = True
            self.stale_lock = lock.previous
        try:
            exists = self.path.exists() and self.path.stat().st_size > 0  # again, under the lock
            if exists:
                self._check_header()
            self.conn = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
            self.conn.execute("PRAGMA busy_timeout = 60000")
            if exists:
                self._check_schema()
            else:
                self._create()
            self.conn.execute("PRAGMA journal_mode = WAL")
            with self.transaction() as c:
                for stmt in _INNER_SCHEMA.split(";"):
                    if stmt.strip():
                        c.execute(stmt)
            # WAL + NORMAL: a committed round survives a killed process (SIGKILL); only an OS crash or
            # power loss can drop the last rounds, which a resume then recomputes.
            self.conn.execute("PRAGMA synchronous = NORMAL")
        except BaseException as exc:
            self.close()
            if isinstance(exc, sqlite3.DatabaseError):
                raise StoreError(f"{self.path} is not a readable srl-gym study store: {exc}") from exc
            raise
        self._tables = {"inner_evals", "artifacts"}

    def _check_writable(self) -> None:
        """Refuse a read-only file or folder before anything is read, replayed or computed."""
        folder = self.path.parent if str(self.path.parent) else Path(".")
        hint = "copy the study folder somewhere writable to resume it, or read it with python -m design_loop.report"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(prefix=".srl-gym-write-test-", dir=folder)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise StoreError(f"folder {folder} is not writable ({exc.strerror or exc}); a study store writes "
                             f"{self.path.name}, its -wal, -shm and .lock files there: {hint}") from None
        if self.path.exists():
            try:
                os.close(os.open(self.path, os.O_RDWR))
            except OSError as exc:
                raise StoreError(f"{self.path} is read-only ({exc.strerror or exc}); it cannot be resumed or "
                                 f"written: {hint}") from None

    def _open_readonly(self) -> None:
        uri = "file:" + quote(str(self.path.resolve()))
        wal = Path(str(self.path) + "-wal")
        try:
            try:
                self.conn = sqlite3.connect(uri + "?mode=ro", uri=True, timeout=60.0, isolation_level=None)
                self.conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            except sqlite3.OperationalError:
                # A read-only folder without the -shm file: read the main file as immutable, which is only right
                # when no writes wait in the -wal file.
                if self.conn is not None:
                    self.conn.close()
                self.conn = None
                if wal.exists() and wal.stat().st_size > 0:
                    raise StoreError(f"{self.path} cannot be read in place: its folder is read-only and {wal.name} "
                                     f"holds writes not yet in the main file; copy the folder somewhere writable "
                                     f"and read the copy") from None
                self.conn = sqlite3.connect(uri + "?mode=ro&immutable=1", uri=True, isolation_level=None)
            self.conn.execute("PRAGMA busy_timeout = 60000")
            self._check_schema()
            self._tables = {r[0] for r in self.conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        except BaseException as exc:
            self.close()
            if isinstance(exc, sqlite3.DatabaseError):
                raise StoreError(f"{self.path} is not a readable srl-gym study store: {exc}") from exc
            raise

    def _check_header(self) -> None:
        with open(self.path, "rb") as fh:
            head = fh.read(16)
        if head != b"SQLite format 3\x00":
            raise StoreError(f"{self.path} is not an SQLite file (corrupt or foreign); it was left untouched. "
                             f"Pass another --out folder or move the file away.")

    def _check_schema(self) -> None:
        try:
            rows = dict(self.conn.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path} is an SQLite file but not an srl-gym study store ({exc}); "
                             f"it was left untouched") from exc
        if rows.get("format") != FORMAT:
            raise StoreError(f"{self.path} is not an srl-gym study store (format {rows.get('format')!r}); "
                             f"it was left untouched")
        if int(rows.get("schema_version", -1)) != SCHEMA_VERSION:
            raise StoreError(f"{self.path} has schema version {rows.get('schema_version')}, this srl-gym reads "
                             f"version {SCHEMA_VERSION}")
        if self.worker_of is not None:  # the lock holder checked the file when it opened it
            return
        try:
            check = [r[0] for r in self.conn.execute("PRAGMA quick_check").fetchall()]
        except sqlite3.DatabaseError as exc:
            check = [str(exc)]
        if check != ["ok"]:
            found = "; ".join(" ".join(c.split()) for c in check[:3]) + ("; ..." if len(check) > 3 else "")
            raise StoreError(f"{self.path} failed SQLite's integrity check ({found}); it was left untouched. "
                             f"Restore a copy, or salvage what is readable with: sqlite3 {self.path} .recover | "
                             f"sqlite3 recovered.sqlite")

    def _create(self) -> None:
        with self.transaction():
            for stmt in _SCHEMA.split(";"):
                if stmt.strip():
                    self.conn.execute(stmt)
            self.conn.executemany("INSERT INTO meta VALUES (?, ?)", [
                ("format", FORMAT), ("schema_version", str(SCHEMA_VERSION)), ("created", str(time.time())),
            ])

    # ------------------------------------------------------------------------------ helpers
    def transaction(self):
        """``with store.transaction() as conn``: one write transaction (refused on a read-only store and in a
        worker whose parent, the lock holder, is gone)."""
        store = self
        if self.readonly:
            raise StoreError(f"{self.path} was opened read-only; it cannot be written")
        if self.worker_of is not None and os.getppid() != self.worker_of:
            raise StoreError(f"{self.path}: the process holding the store (pid {self.worker_of}) is gone; this "
                             f"worker (pid {os.getpid()}) stops without writing")

        class _Tx:
            def __enter__(self):
                try:
                    store.conn.execute("BEGIN IMMEDIATE")
                except sqlite3.Error as exc:
                    raise StoreError(f"{store.path}: cannot start a write ({exc})") from exc
                return store.conn

            def __exit__(self, exc_type, exc, tb):
                try:
                    store.conn.execute("ROLLBACK" if exc_type else "COMMIT")
                except sqlite3.Error as err:
                    if exc_type is None:
                        raise StoreError(f"{store.path}: the write could not be committed ({err})") from err
                return False

        return _Tx()

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None
        if self._locked:
            self._locked = False
            _release_shared(self.path)

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    def _has(self, table: str) -> bool:
        return table in self._tables or table in ("runs", "evaluations", "iterations", "meta")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------------------ runs
    def _match_run(self, conn, study: str, algorithm: str, variant: str, seed: int, cfg: str) -> int | None:
        row = conn.execute("SELECT run_id, config FROM runs WHERE study=? AND algorithm=? AND variant=? AND seed=?",
                           (study, algorithm, variant, int(seed))).fetchone()
        if row is None:
            return None
        if row[1] != cfg:
            old, new = json.loads(row[1]), json.loads(cfg)
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise StoreError(
                f"run ({study}, {algorithm}, {variant}, seed {seed}) exists in {self.path} with a different "
                f"configuration (changed: {', '.join(diff) or 'formatting'}); nothing was written. Use a new --out "
                f"folder to run a changed study", usage=True)
        return int(row[0])

    @_guard
    def find_run(self, study: str, algorithm: str, variant: str, seed: int, config: dict) -> int | None:
        """The stored run with this identity (None if there is none); raises if its configuration differs.
        Reads only: the resume check before anything is written."""
        return self._match_run(self.conn, study, algorithm, variant, seed, json.dumps(config, sort_keys=True))

    @_guard
    def get_or_create_run(self, study: str, algorithm: str, variant: str, seed: int, config: dict) -> int:
        cfg = json.dumps(config, sort_keys=True)
        with self.transaction() as c:
            run_id = self._match_run(c, study, algorithm, variant, seed, cfg)
            if run_id is not None:
                return run_id
            cur = c.execute(
                "INSERT INTO runs (study, algorithm, variant, seed, config, versions, status, created) "
                "VALUES (?, ?, ?, ?, ?, ?, 'running', ?)",
                (study, algorithm, variant, int(seed), cfg, json.dumps(package_versions()), time.time()),
            )
            return int(cur.lastrowid)

    @_guard
    def run_status(self, run_id: int) -> str:
        return self.conn.execute("SELECT status FROM runs WHERE run_id=?", (run_id,)).fetchone()[0]

    @_guard
    def finish_run(self, run_id: int) -> None:
        with self.transaction() as c:
            c.execute("UPDATE runs SET status='complete', finished=? WHERE run_id=?", (time.time(), run_id))

    @_guard
    def runs(self, study: str | None = None) -> list[dict]:
        q = "SELECT run_id, study, algorithm, variant, seed, config, versions, status FROM runs"
        rows = self.conn.execute(q + (" WHERE study=?" if study else "") + " ORDER BY run_id",
                                 (study,) if study else ()).fetchall()
        keys = ("run_id", "study", "algorithm", "variant", "seed", "config", "versions", "status")
        return [dict(zip(keys, r)) for r in rows]

    # ------------------------------------------------------------------------------ evaluations
    @_guard
    def stored_evaluations(self, run_id: int) -> list[StoredEval]:
        rows = self.conn.execute(
            "SELECT x, cost, objectives, status FROM evaluations WHERE run_id=? ORDER BY eval_index", (run_id,)
        ).fetchall()
        return [StoredEval(_loads(x), float("inf") if c is None else float(c), _loads(o), s) for x, c, o, s in rows]

    @_guard
    def write_round(self, run_id: int, first_index: int, iteration: int, rnd: int, X: np.ndarray, cost: np.ndarray,
                    F: np.ndarray | None, status: list[str], wall_time: float,
                    completed_iteration: tuple[int, float, np.ndarray, int, float] | None = None) -> None:
        """Write one ask/tell round (and the iteration summary it completed) in one transaction."""
        per_point = wall_time / max(len(X), 1)
        rows = [
            (run_id, first_index + i, iteration, rnd, _dumps(X[i]), None if F is None else _dumps(F[i]),
             None if not np.isfinite(cost[i]) else float(cost[i]), status[i], per_point)
            for i in range(len(X))
        ]
        with self.transaction() as c:
            c.executemany("INSERT INTO evaluations VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
            if completed_iteration is not None:
                it, best, xb, n_evals, wt = completed_iteration
                c.execute("INSERT INTO iterations VALUES (?, ?, ?, ?, ?, ?)",
                          (run_id, it, None if not np.isfinite(best) else float(best), _dumps(xb), n_evals, wt))

    @_guard
    def write_iteration(self, run_id: int, iteration: int, best: float, xb, n_evals: int, wall_time: float) -> None:
        with self.transaction() as c:
            c.execute("INSERT OR IGNORE INTO iterations VALUES (?, ?, ?, ?, ?, ?)",
                      (run_id, iteration, None if not np.isfinite(best) else float(best), _dumps(xb), n_evals,
                       wall_time))

    @_guard
    def iterations(self, run_id: int) -> list[tuple[int, float, np.ndarray | None, int, float]]:
        rows = self.conn.execute(
            "SELECT iteration, best_cost, best_x, n_evals, wall_time FROM iterations WHERE run_id=? ORDER BY iteration",
            (run_id,),
        ).fetchall()
        return [(i, float("inf") if b is None else b, _loads(x), n, w) for i, b, x, n, w in rows]

    # ------------------------------------------------------------------------------ bi-level inner evaluations
    @_guard
    def get_inner(self, keys) -> dict[str, dict]:
        """Stored inner results by key (only the keys present)."""
        keys = list(keys)
        out: dict[str, dict] = {}
        if not self._has("inner_evals"):
            return out
        for i in range(0, len(keys), 500):
            part = keys[i : i + 500]
            q = ("SELECT key, status, reason, score, metrics, provenance, attempts, wall_time FROM inner_evals "
                 f"WHERE key IN ({','.join('?' * len(part))})")
            for k, st, rs, sc, m, p, a, w in self.conn.execute(q, part).fetchall():
                out[k] = {"key": k, "status": st, "reason": rs, "score": sc, "metrics": json.loads(m),
                          "provenance": json.loads(p), "attempts": a, "wall_time": w}
        return out

    @_guard
    def put_inner(self, study: str, job: dict, result: dict, attempts: int = 1) -> bool:
        """Store one inner result (its own transaction); returns False if the key was already stored."""
        score = result.get("score")
        with self.transaction() as c:
            cur = c.execute(
                "INSERT OR IGNORE INTO inner_evals VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (result["key"], study, job["task"], job["mode"], _dumps(job["x"]), json.dumps(job, sort_keys=True),
                 result["status"], result.get("reason", ""), None if score is None else float(score),
                 json.dumps(result.get("metrics", {})), json.dumps(result.get("provenance", {}), sort_keys=True),
                 int(attempts), float(result.get("wall_time", 0.0)), time.time()))
            return cur.rowcount == 1

    @_guard
    def delete_failed_inner(self, study: str, mode: str) -> int:
        """Remove the ``failed`` inner results of ``mode`` (a study stopped because all of them failed: they record
        a broken setup, not outcomes of designs, and a rerun after the fix must compute them). Returns how many."""
        with self.transaction() as c:
            return c.execute("DELETE FROM inner_evals WHERE study=? AND mode=? AND status='failed'",
                             (study, mode)).rowcount

    @_guard
    def inner_rows(self, study: str | None = None) -> list[dict]:
        if not self._has("inner_evals"):
            return []
        q = ("SELECT key, study, task, mode, x, job, status, reason, score, metrics, provenance, attempts, wall_time "
             "FROM inner_evals" + (" WHERE study=?" if study else "") + " ORDER BY created, key")
        rows = self.conn.execute(q, (study,) if study else ()).fetchall()
        return [{"key": k, "study": st, "task": t, "mode": m, "x": _loads(x), "job": json.loads(j), "status": s,
                 "reason": r, "score": sc, "metrics": json.loads(me), "provenance": json.loads(p), "attempts": a,
                 "wall_time": w} for k, st, t, m, x, j, s, r, sc, me, p, a, w in rows]

    @_guard
    def get_artifact(self, key: str) -> dict | None:
        if not self._has("artifacts"):
            return None
        row = self.conn.execute("SELECT kind, path, sha256, info FROM artifacts WHERE key=?", (key,)).fetchone()
        return None if row is None else {"kind": row[0], "path": row[1], "sha256": row[2], "info": json.loads(row[3])}

    @_guard
    def put_artifact(self, key: str, kind: str, path: str, sha256: str, info: dict) -> None:
        with self.transaction() as c:
            c.execute("INSERT OR REPLACE INTO artifacts VALUES (?, ?, ?, ?, ?, ?)",
                      (key, kind, path, sha256, json.dumps(info, sort_keys=True), time.time()))

    def count(self, table: str) -> int:
        if table not in ("runs", "evaluations", "iterations", "inner_evals", "artifacts"):
            raise ValueError(table)
        if not self._has(table):
            return 0
        return int(self.conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0])
