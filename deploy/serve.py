"""Serve the whole site: granian (WSGI: every page and the media, deploy/web_server.py), daphne (ASGI: the
live head's WebSockets) and the background report worker, as one command that starts all and stops all.

    python -m deploy.serve            # pages on VPL_BIND (127.0.0.1:8000), WebSockets on VPL_LIVE_BIND (127.0.0.1:8001)

The live pages open their WebSocket on the daphne port (``VPL_LIVE_WS_PORT``, set here from
VPL_LIVE_BIND) unless a proxy routes ``/ws/`` to daphne on the site's own port (docs/deploy.md).
The staff report is built by the worker (``manage.py report_worker``), never inside a request;
VPL_REPORT_WORKER=0 leaves it out (when the service manager runs it separately); if it exits, it is
started again after a pause. If either server exits, everything is stopped and the command exits with
that server's status.
"""
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping

from deploy.process import ROOT, stop_groups
from deploy.web_server import web_command

RESTARTED = ("report worker",)   # a crashed report worker must not take the site down with it
RESTART_PAUSE_S = 5.0


def commands(env: Mapping[str, str]) -> dict[str, list[str]]:
    host, _, port = env["VPL_LIVE_BIND"].rpartition(":")
    out = {
        "granian": web_command(env),
        "daphne": [sys.executable, "-m", "daphne", "-b", host or "127.0.0.1", "-p", port,
                   "--proxy-headers", "evalsite.asgi:application"],
    }
    if env.get("VPL_REPORT_WORKER", "1") != "0":
        out["report worker"] = [sys.executable, str(ROOT / "manage.py"), "report_worker"]
    return out


def main() -> int:
    env = dict(os.environ)
    env.setdefault("VPL_BIND", "127.0.0.1:8000")
    env.setdefault("VPL_LIVE_BIND", "127.0.0.1:8001")
    env.setdefault("VPL_LIVE_WS_PORT", env["VPL_LIVE_BIND"].rpartition(":")[2])
    wanted = commands(env)

    def start(name):
        return subprocess.Popen(wanted[name], cwd=ROOT, env=env, start_new_session=True)

    children = {name: start(name) for name in wanted}
    restart_at = {}
    stopping = []

    def stop(*_):
        stopping.append(True)

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    status = 0
    try:
        while not stopping:
            for name, child in children.items():
                code = child.poll()
                if code is None:
                    continue
                if name in RESTARTED:
                    if name not in restart_at:
                        print(f"serve: {name} exited with status {code}; starting it again in {RESTART_PAUSE_S:g} s",
                              file=sys.stderr)
                        restart_at[name] = time.monotonic() + RESTART_PAUSE_S
                    elif time.monotonic() >= restart_at[name]:
                        children[name] = start(name)
                        del restart_at[name]
                    continue
                print(f"serve: {name} exited with status {code}; stopping the others", file=sys.stderr)
                status = code or 1
                stopping.append(True)
            time.sleep(0.2)
    finally:
        stop_groups(children.values())
    return status


if __name__ == "__main__":
    sys.exit(main())
