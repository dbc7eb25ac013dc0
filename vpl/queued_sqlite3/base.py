"""Django's SQLite backend with its writers queued on a lock file (and its placeholder conversion remembered).

SQLite lets one connection write at a time. A writer that finds the database locked sleeps in SQLite's
busy handler for 1, 2, 5, 10, ... 100 ms before it looks again, so under a burst of answers the lock is
often free while every waiter sleeps on: on two cores the server then idled a third of the time. Here a
writer first takes an exclusive flock(2) on ``<database>.writers`` (polled every 50 us to 1 ms), so
waiters follow each other within a fraction of a millisecond, across threads and processes. The wait
gives up after the connection's ``timeout`` with SQLite's own "database is locked" error, which the site
answers with a retryable 503 (evalsite.middleware). A lock held by a process that dies is released by
the kernel. In-memory databases are not queued.
"""
import fcntl
import functools
import os
import time
from collections.abc import Callable
from typing import Any

from django.db.backends.sqlite3 import base

WRITES = ("INSERT", "UPDATE", "DELETE", "REPLACE")
FIRST_WAIT, LONGEST_WAIT = 50e-6, 1e-3


class WriterQueue:
    """One connection's place in the queue: its own open file, since flock(2) locks belong to one."""

    def __init__(self, path: str, timeout: float):
        self.path, self.timeout = path, timeout
        self.fd: int | None = None
        self.held = False

    def acquire(self) -> None:
        if self.fd is None:
            self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o600)
        fd = self.fd
        deadline, wait = time.monotonic() + self.timeout, FIRST_WAIT
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                self.held = True
                return
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise base.Database.OperationalError("database is locked") from None
                time.sleep(wait)
                wait = min(2 * wait, LONGEST_WAIT)

    def release(self) -> None:
        if self.held and self.fd is not None:
            self.held = False
            fcntl.flock(self.fd, fcntl.LOCK_UN)

    def close(self) -> None:
        self.release()
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


@functools.lru_cache(maxsize=2048)
def qmark_query(query: str) -> str:
    """Django's "format" to "qmark" conversion of a query (SQLiteCursorWrapper.convert_query), remembered:
    its look-behind regex cost 7-26 us per statement on 200-600 characters of SQL, against 0.2 us for a
    lookup, and a site runs the same few statements over and over."""
    return base.FORMAT_QMARK_REGEX.sub("?", query).replace("%%", "%")


class QueuedCursor(base.SQLiteCursorWrapper):
    """A write outside a transaction (autocommit) takes the queue for its one statement (``execute``) or
    its one batch (``executemany``, whose rows each commit on their own, all while the queue is held).
    Queries are converted to SQLite's placeholders through qmark_query."""

    queue: WriterQueue | None = None

    def _queue_for(self, query: str) -> WriterQueue | None:
        """The queue when this statement must take it (a write outside a transaction), else None."""
        if self.queue is None or self.connection.in_transaction or not query.lstrip()[:7].upper().startswith(WRITES):
            return None
        return self.queue

    def _run(self, run: Callable[..., Any], query: str, *args: Any) -> Any:
        queue = self._queue_for(query)
        if queue is None:
            return run(query, *args)
        queue.acquire()
        try:
            return run(query, *args)
        finally:
            queue.release()

    def execute(self, query: str, params: Any = None) -> Any:
        return self._run(super().execute, query, params)

    def convert_query(self, query: str, *, param_names: list[str] | None = None) -> str:
        if param_names is None:
            return qmark_query(query)
        return super().convert_query(query, param_names=param_names)

    def executemany(self, query: str, param_list: Any) -> Any:
        return self._run(super().executemany, query, param_list)


class DatabaseWrapper(base.DatabaseWrapper):
    queue: WriterQueue | None = None

    def get_new_connection(self, conn_params: dict[str, Any]) -> Any:
        connection = super().get_new_connection(conn_params)
        if not self.is_in_memory_db():
            self.queue = WriterQueue(f"{self.settings_dict['NAME']}.writers", float(conn_params.get("timeout", 5)))
        return connection

    def create_cursor(self, name: str | None = None) -> QueuedCursor:
        cursor = self.connection.cursor(factory=QueuedCursor)
        cursor.queue = self.queue
        return cursor

    def _start_transaction_under_autocommit(self) -> None:
        if self.queue is not None:
            with self.wrap_database_errors:
                self.queue.acquire()
        try:
            super()._start_transaction_under_autocommit()
        except BaseException:
            self._release_queue()
            raise

    def _release_queue(self) -> None:
        if self.queue is not None:
            self.queue.release()

    def _commit(self) -> None:
        try:
            super()._commit()
        finally:
            self._release_queue()

    def _rollback(self) -> None:
        try:
            super()._rollback()
        finally:
            self._release_queue()

    def _close(self) -> None:
        try:
            super()._close()
        finally:
            if self.queue is not None:
                self.queue.close()
                self.queue = None
