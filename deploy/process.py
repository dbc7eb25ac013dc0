"""Run the site's servers as child processes on loopback ports: the WSGI server (granian, deploy/web_server.py)
and daphne (the live head's WebSockets), for the load benchmark and the fault and browser tests."""
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterable
from contextlib import contextmanager, suppress
from pathlib import Path

from deploy.web_server import web_command

ROOT = Path(__file__).resolve().parent.parent


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def database_url(settings_dict):
    """The DATABASE_URL that points a child process at the database described by ``settings_dict``."""
    if settings_dict["ENGINE"].endswith("sqlite3"):
        return f"sqlite:///{settings_dict['NAME']}"
    user = settings_dict.get("USER") or ""
    host = settings_dict.get("HOST") or "127.0.0.1"
    port = settings_dict.get("PORT") or 5432
    return f"postgres://{user}@{host}:{port}/{settings_dict['NAME']}"


def stop_groups(procs: Iterable[subprocess.Popen], timeout: float = 20.0, resend_every: float = 1.0) -> None:
    """Stop the process groups led by ``procs`` (started with ``start_new_session``): SIGTERM, sent again every
    ``resend_every`` seconds while a group's leader runs, then SIGKILL for what is left after ``timeout``.

    Why again: a granian worker installs its SIGTERM handler only after it has imported the app (seconds), so a
    SIGTERM that arrives while it imports runs the handler it inherited from the master and is lost; the master
    then waits for that worker forever.
    """
    running = [p for p in procs if p.poll() is None]
    deadline = time.monotonic() + timeout
    while running and time.monotonic() < deadline:
        for proc in running:
            with suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
        resend_at = min(deadline, time.monotonic() + resend_every)
        while running and time.monotonic() < resend_at:
            time.sleep(0.05)
            running = [p for p in running if p.poll() is None]
    for proc in running:
        with suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


class Server:
    """The site's WSGI server (as ``python -m deploy.serve`` runs it, without daphne and the report worker)."""

    def __init__(self, env, workers=2, port=None, threads=2):
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.env = {**os.environ, "VPL_WEB_WORKERS": str(workers), "VPL_WEB_THREADS": str(threads),
                    "VPL_WEB_ACCESSLOG": "0", **env, "VPL_BIND": f"127.0.0.1:{self.port}"}
        self.proc = None

    name = "granian"

    def command(self):
        return web_command(self.env)

    def ready(self):
        """True once the server answers; raises OSError while it cannot."""
        with urllib.request.urlopen(self.url + "/health/", timeout=2) as r:
            return r.status == 200

    def start(self, timeout=60):
        # A file, not a pipe: a chatty server must never block on a full pipe nobody reads.
        self.log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(self.command(), cwd=ROOT, env=self.env, start_new_session=True,
                                     stdout=self.log, stderr=self.log)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                self.log.seek(0)
                raise RuntimeError(f"{self.name} exited with {self.proc.returncode}: {self.log.read().decode()[-2000:]}")
            try:
                if self.ready():
                    return self
            except OSError:
                time.sleep(0.2)
        self.stop()
        raise RuntimeError(f"{self.name} did not start on {self.url} within {timeout}s")

    def kill(self):
        """SIGKILL the master and its workers at once, as a crash or an OOM kill would."""
        os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait()

    def stop(self):
        if self.proc:
            stop_groups([self.proc])


@contextmanager
def running(env, workers=2, port=None):
    server = Server(env, workers=workers, port=port).start()
    try:
        yield server
    finally:
        server.stop()


class AsgiServer(Server):
    """daphne serving ``evalsite.asgi`` (the live head's WebSockets) on a loopback port."""

    name = "daphne"

    def command(self):
        return [sys.executable, "-m", "daphne", "-b", "127.0.0.1", "-p", str(self.port), "evalsite.asgi:application"]

    def ready(self):
        with socket.create_connection(("127.0.0.1", self.port), timeout=1):
            return True
