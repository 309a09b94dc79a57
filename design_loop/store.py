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
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path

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
    """The study file is missing, corrupt, foreign or from an incompatible version."""


def package_versions() -> dict[str, str]:
    """Versions of the packages a result depends on (provenance)."""
    import importlib.metadata as md
    import platform

    out = {"python": platform.python_version()}
    for pkg in ("srl-gym", "numpy", "scipy", "mujoco", "gymnasium", "pymoo", "niapy"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            pass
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
    """One study file. Safe for several processes (WAL journal, busy timeout)."""

    def __init__(self, path: str | os.PathLike, create: bool = True):
        self.path = Path(path)
        exists = self.path.exists() and self.path.stat().st_size > 0
        if not exists and not create:
            raise StoreError(f"study file {self.path} does not exist")
        if exists:
            self._check_header()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self.conn = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
        try:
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
        except sqlite3.DatabaseError as exc:
            self.conn.close()
            raise StoreError(f"{self.path} is not a readable srl-gym study store: {exc}") from exc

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
        self.conn.execute("PRAGMA quick_check").fetchone()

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
        store = self

        class _Tx:
            def __enter__(self):
                store.conn.execute("BEGIN IMMEDIATE")
                return store.conn

            def __exit__(self, exc_type, exc, tb):
                store.conn.execute("ROLLBACK" if exc_type else "COMMIT")
                return False

        return _Tx()

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------------------ runs
    def get_or_create_run(self, study: str, algorithm: str, variant: str, seed: int, config: dict) -> int:
        cfg = json.dumps(config, sort_keys=True)
        with self.transaction() as c:
            row = c.execute("SELECT run_id, config FROM runs WHERE study=? AND algorithm=? AND variant=? AND seed=?",
                            (study, algorithm, variant, int(seed))).fetchone()
            if row is not None:
                if row[1] != cfg:
                    raise StoreError(
                        f"run ({study}, {algorithm}, {variant}, seed {seed}) exists in {self.path} with a different "
                        f"configuration; use a new --out folder to run a changed study"
                    )
                return int(row[0])
            cur = c.execute(
                "INSERT INTO runs (study, algorithm, variant, seed, config, versions, status, created) "
                "VALUES (?, ?, ?, ?, ?, ?, 'running', ?)",
                (study, algorithm, variant, int(seed), cfg, json.dumps(package_versions()), time.time()),
            )
            return int(cur.lastrowid)

    def run_status(self, run_id: int) -> str:
        return self.conn.execute("SELECT status FROM runs WHERE run_id=?", (run_id,)).fetchone()[0]

    def finish_run(self, run_id: int) -> None:
        with self.transaction() as c:
            c.execute("UPDATE runs SET status='complete', finished=? WHERE run_id=?", (time.time(), run_id))

    def runs(self, study: str | None = None) -> list[dict]:
        q = "SELECT run_id, study, algorithm, variant, seed, config, versions, status FROM runs"
        rows = self.conn.execute(q + (" WHERE study=?" if study else "") + " ORDER BY run_id",
                                 (study,) if study else ()).fetchall()
        keys = ("run_id", "study", "algorithm", "variant", "seed", "config", "versions", "status")
        return [dict(zip(keys, r)) for r in rows]

    # ------------------------------------------------------------------------------ evaluations
    def stored_evaluations(self, run_id: int) -> list[StoredEval]:
        rows = self.conn.execute(
            "SELECT x, cost, objectives, status FROM evaluations WHERE run_id=? ORDER BY eval_index", (run_id,)
        ).fetchall()
        return [StoredEval(_loads(x), float("inf") if c is None else float(c), _loads(o), s) for x, c, o, s in rows]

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

    def write_iteration(self, run_id: int, iteration: int, best: float, xb, n_evals: int, wall_time: float) -> None:
        with self.transaction() as c:
            c.execute("INSERT OR IGNORE INTO iterations VALUES (?, ?, ?, ?, ?, ?)",
                      (run_id, iteration, None if not np.isfinite(best) else float(best), _dumps(xb), n_evals,
                       wall_time))

    def iterations(self, run_id: int) -> list[tuple[int, float, np.ndarray | None, int, float]]:
        rows = self.conn.execute(
            "SELECT iteration, best_cost, best_x, n_evals, wall_time FROM iterations WHERE run_id=? ORDER BY iteration",
            (run_id,),
        ).fetchall()
        return [(i, float("inf") if b is None else b, _loads(x), n, w) for i, b, x, n, w in rows]

    # ------------------------------------------------------------------------------ bi-level inner evaluations
    def get_inner(self, keys) -> dict[str, dict]:
        """Stored inner results by key (only the keys present)."""
        keys = list(keys)
        out: dict[str, dict] = {}
        for i in range(0, len(keys), 500):
            part = keys[i : i + 500]
            q = ("SELECT key, status, reason, score, metrics, provenance, attempts, wall_time FROM inner_evals "
                 f"WHERE key IN ({','.join('?' * len(part))})")
            for k, st, rs, sc, m, p, a, w in self.conn.execute(q, part).fetchall():
                out[k] = {"key": k, "status": st, "reason": rs, "score": sc, "metrics": json.loads(m),
                          "provenance": json.loads(p), "attempts": a, "wall_time": w}
        return out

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

    def inner_rows(self, study: str | None = None) -> list[dict]:
        q = ("SELECT key, study, task, mode, x, job, status, reason, score, metrics, provenance, attempts, wall_time "
             "FROM inner_evals" + (" WHERE study=?" if study else "") + " ORDER BY created, key")
        rows = self.conn.execute(q, (study,) if study else ()).fetchall()
        return [{"key": k, "study": st, "task": t, "mode": m, "x": _loads(x), "job": json.loads(j), "status": s,
                 "reason": r, "score": sc, "metrics": json.loads(me), "provenance": json.loads(p), "attempts": a,
                 "wall_time": w} for k, st, t, m, x, j, s, r, sc, me, p, a, w in rows]

    def get_artifact(self, key: str) -> dict | None:
        row = self.conn.execute("SELECT kind, path, sha256, info FROM artifacts WHERE key=?", (key,)).fetchone()
        return None if row is None else {"kind": row[0], "path": row[1], "sha256": row[2], "info": json.loads(row[3])}

    def put_artifact(self, key: str, kind: str, path: str, sha256: str, info: dict) -> None:
        with self.transaction() as c:
            c.execute("INSERT OR REPLACE INTO artifacts VALUES (?, ?, ?, ?, ?, ?)",
                      (key, kind, path, sha256, json.dumps(info, sort_keys=True), time.time()))

    def count(self, table: str) -> int:
        if table not in ("runs", "evaluations", "iterations", "inner_evals", "artifacts"):
            raise ValueError(table)
        return int(self.conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0])
