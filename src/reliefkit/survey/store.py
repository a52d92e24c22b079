"""Survey responses in SQLite: written as they arrive, durable across server restarts.

The database runs in WAL mode with ``synchronous=FULL``, so a response is on disk before the
server answers 201, and readers (``reliefkit survey stats``) never block the server. Each
thread that uses a store has its own connection, kept open until :meth:`ResponseStore.close`
(closing the last connection of a WAL database checkpoints it: once per answer would make every
write several times dearer); writers of one store take turns on a lock, so they queue in order
instead of polling SQLite's busy handler.

A participant is recorded with their first answer (``add(..., register=True)``): the server
hands out signed ids (:mod:`.guard`) with the key :meth:`ResponseStore.secret` keeps here.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import sqlite3
import threading
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

__all__ = ["Answer", "DuplicateResponse", "Response", "ResponseStore"]

#: 2 added the secrets table; a version 1 database is upgraded in place
SCHEMA_VERSION = 2

_SCHEMA = """
CREATE TABLE IF NOT EXISTS study (
    uid TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS participants (
    id TEXT PRIMARY KEY,
    created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS responses (
    participant TEXT NOT NULL REFERENCES participants(id),
    set_id TEXT NOT NULL,
    ranks TEXT NOT NULL,
    shown TEXT NOT NULL,
    created TEXT NOT NULL,
    PRIMARY KEY (participant, set_id)
);
CREATE TABLE IF NOT EXISTS secrets (
    name TEXT PRIMARY KEY,
    value BLOB NOT NULL
);
"""


class DuplicateResponse(ValueError):
    """The participant has already answered this set."""


@dataclass(frozen=True)
class Answer:
    """One answer to store: a participant's ranks (item → rank) for one set, and the items in
    the order they were shown."""

    participant: str
    set_id: str
    ranks: Mapping[str, float]
    shown: Sequence[str]


@dataclass(frozen=True)
class Response:
    """One stored answer: a participant's ranks (item → rank, 1 = best) for one set."""

    participant: str
    set_id: str
    ranks: Mapping[str, float]
    shown: tuple[str, ...]
    created: str


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


class ResponseStore:
    """The responses of one study, in ``path`` (created on first use).

    Parameters
    ----------
    path : path-like
        The SQLite file.
    study_uid : str
        The study's uid; a database made for another study is refused, so answers are never
        mixed across studies.
    create : bool
        Create the database when it does not exist (``False``: a missing file is an error).
    """

    def __init__(self, path: str | os.PathLike[str], study_uid: str, *, create: bool = True):
        self.path = Path(path)
        self._write_lock = threading.Lock()
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._connections_lock = threading.Lock()
        if not create and not self.path.is_file():
            raise ValueError(f"{self.path}: no responses stored yet")
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            version = db.execute("PRAGMA user_version").fetchone()[0]
            if version not in (0, 1, SCHEMA_VERSION):
                raise ValueError(f"{self.path}: unsupported schema version {version}")
            with self._write_lock, self._transaction(db):
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
                row = db.execute("SELECT uid FROM study").fetchone()
                if row is None:
                    db.execute("INSERT INTO study (uid) VALUES (?)", (study_uid,))
                elif row[0] != study_uid:
                    raise ValueError(f"{self.path} holds the responses of another study "
                                     f"(uid {row[0]}, not {study_uid})")
                db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    @contextlib.contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = getattr(self._local, "db", None)
        if db is None:
            # autocommit mode: transactions are opened explicitly with BEGIN IMMEDIATE; used by
            # its own thread only, closed by close() from whichever thread ends the store
            db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None,
                                 check_same_thread=False)
            db.execute("PRAGMA synchronous=FULL")
            db.execute("PRAGMA foreign_keys=ON")
            self._local.db = db
            with self._connections_lock:
                self._connections.append(db)
        yield db

    def close(self) -> None:
        """Close every thread's connection (the store reopens one on its next use)."""
        with self._connections_lock:
            connections, self._connections = self._connections, []
            self._local = threading.local()
        for db in connections:
            db.close()

    @staticmethod
    @contextlib.contextmanager
    def _transaction(db: sqlite3.Connection) -> Iterator[None]:
        db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    def secret(self, name: str) -> bytes:
        """A 32-byte random secret kept in the database under ``name``, made on first use."""
        with self._connect() as db:
            row = db.execute("SELECT value FROM secrets WHERE name = ?", (name,)).fetchone()
            if row is not None:
                return bytes(row[0])
            with self._write_lock, self._transaction(db):
                # another process may have made it since the read above: keep the first one
                db.execute("INSERT OR IGNORE INTO secrets (name, value) VALUES (?, ?)",
                           (name, secrets.token_bytes(32)))
                row = db.execute("SELECT value FROM secrets WHERE name = ?", (name,)).fetchone()
        return bytes(row[0])

    def new_participant(self) -> str:
        """Issue and record a new participant id (URL-safe, unguessable)."""
        participant = secrets.token_urlsafe(18)
        with self._connect() as db, self._write_lock, self._transaction(db):
            db.execute("INSERT INTO participants (id, created) VALUES (?, ?)",
                       (participant, _now()))
        return participant

    def has_participant(self, participant: str) -> bool:
        with self._connect() as db:
            row = db.execute("SELECT 1 FROM participants WHERE id = ?", (participant,)).fetchone()
        return row is not None

    def answered(self, participant: str) -> set[str]:
        """The ids of the sets this participant has answered."""
        with self._connect() as db:
            rows = db.execute("SELECT set_id FROM responses WHERE participant = ?",
                              (participant,)).fetchall()
        return {row[0] for row in rows}

    def add(self, participant: str, set_id: str, ranks: Mapping[str, float],
            shown: Sequence[str], *, register: bool = False) -> int:
        """Store one answer, durably, or raise and store nothing.

        Parameters
        ----------
        participant : str
            The participant's id.
        set_id : str
            The set answered.
        ranks : mapping
            Item → rank (1 = best).
        shown : sequence of str
            The items in the order the participant saw them.
        register : bool
            Record ``participant`` with this answer when it is not recorded yet (the server's
            ids are signed, so it has checked them); ``False``: an unrecorded id is an error.

        Returns
        -------
        int
            How many sets this participant has answered, this one included.

        Raises
        ------
        DuplicateResponse
            The participant already answered ``set_id``.
        ValueError
            ``participant`` was never issued (without ``register``).
        """
        [outcome] = self.add_many([Answer(participant, set_id, ranks, shown)], register=register)
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    def add_many(self, answers: Sequence[Answer], *,
                 register: bool = False) -> list[int | ValueError]:
        """Store several answers in one transaction: one disk sync for all of them.

        Each answer is taken or refused on its own, as :meth:`add` would; the whole batch is
        lost only when the transaction fails (then this raises and nothing is stored).

        Returns
        -------
        list
            Per answer: how many sets its participant has answered, or the
            :class:`DuplicateResponse` or ``ValueError`` (unknown participant) that refused it.
        """
        created = _now()
        outcomes: list[int | ValueError] = []
        with self._connect() as db, self._write_lock, self._transaction(db):
            for answer in answers:
                if register:
                    db.execute("INSERT OR IGNORE INTO participants (id, created) VALUES (?, ?)",
                               (answer.participant, created))
                elif db.execute("SELECT 1 FROM participants WHERE id = ?",
                                (answer.participant,)).fetchone() is None:
                    outcomes.append(ValueError("unknown participant"))
                    continue
                inserted = db.execute(
                    "INSERT OR IGNORE INTO responses (participant, set_id, ranks, shown, created)"
                    " VALUES (?, ?, ?, ?, ?)",
                    (answer.participant, answer.set_id,
                     json.dumps(dict(answer.ranks), sort_keys=True),
                     json.dumps(list(answer.shown)), created)).rowcount
                if not inserted:
                    outcomes.append(DuplicateResponse(
                        f"set {answer.set_id!r} was already answered by this participant"))
                    continue
                outcomes.append(int(db.execute(
                    "SELECT COUNT(*) FROM responses WHERE participant = ?",
                    (answer.participant,)).fetchone()[0]))
        return outcomes

    def responses(self) -> list[Response]:
        """Every stored answer, oldest first."""
        with self._connect() as db:
            rows = db.execute("SELECT participant, set_id, ranks, shown, created FROM responses "
                              "ORDER BY created, rowid").fetchall()
        return [Response(p, s, json.loads(r), tuple(json.loads(v)), c)
                for p, s, r, v, c in rows]

    def count(self) -> int:
        """The number of stored answers."""
        with self._connect() as db:
            return int(db.execute("SELECT COUNT(*) FROM responses").fetchone()[0])

    def participant_count(self) -> int:
        """The number of recorded participants (each has answered at least once, unless made
        with :meth:`new_participant`)."""
        with self._connect() as db:
            return int(db.execute("SELECT COUNT(*) FROM participants").fetchone()[0])
