"""What granian charges for the two ways a WSGI application can hand over a response body that is not streamed.

evalsite/wsgi.py hands Django's response over as a list of its one body; Django itself returns the
response object, an iterable that granian pulls a chunk at a time. Two tiny applications return the same
6,000-byte page both ways, each in its own granian (1 worker x 2 threads, as deploy/web_server.py starts
each worker), in alternating rounds; four keep-alive clients send the requests. Printed: the server's CPU
per request (its processes' CPU time from /proc, bench_load's reading, over the requests) and the
requests per second, the median over rounds, and the ratio of the baseline (the iterable, what Django
returns) to the list. Every reply is checked to be the whole page.

    PYTHONPATH=. .venv/bin/python bench/bench_wsgi_body.py [--rounds 5] [--requests 4000]
"""
import argparse
import http.client
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from bench.bench_load import process_tree_cpu
from deploy.process import free_port

BODY_SIZE = 6000
APPS = f'''
BODY = b"x" * {BODY_SIZE}


class Iterable:
    """As Django's HttpResponse reaches the server: iterable, one chunk, closed by the server."""

    def __init__(self, chunks):
        self._chunks = chunks

    def __iter__(self):
        return iter(self._chunks)

    def close(self):
        pass


def as_list(environ, start_response):
    start_response("200 OK", [("Content-Type", "text/html"), ("Content-Length", str(len(BODY)))])
    return [BODY]


def as_iterable(environ, start_response):
    start_response("200 OK", [("Content-Type", "text/html"), ("Content-Length", str(len(BODY)))])
    return Iterable([BODY])
'''


def serve(directory, app, port):
    command = [sys.executable, "-m", "granian", "--interface", "wsgi", "--no-ws", "--host", "127.0.0.1",
               "--port", str(port), "--workers", "1", "--blocking-threads", "2", "--log-level", "warning",
               f"bench_apps:{app}"]
    proc = subprocess.Popen(command, cwd=directory, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while True:
        try:
            connection = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
            connection.request("GET", "/")
            connection.getresponse().read()
            return proc
        except OSError:
            if time.monotonic() > deadline or proc.poll() is not None:
                os.killpg(proc.pid, signal.SIGKILL)
                raise SystemExit(f"granian serving {app} did not start")
            time.sleep(0.1)


def send(port, count, bad):
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    for _ in range(count):
        connection.request("GET", "/")
        reply = connection.getresponse()
        body = reply.read()
        if reply.status != 200 or body != b"x" * BODY_SIZE:
            bad.append(reply.status)


def one_round(directory, app, requests, clients=4):
    """(server CPU ms per request, requests per second) of one granian serving ``app``."""
    port = free_port()
    proc = serve(directory, app, port)
    try:
        bad = []
        send(port, 200, bad)   # warm: connections, the worker's first requests
        cpu, start = process_tree_cpu(proc.pid), time.perf_counter()
        threads = [threading.Thread(target=send, args=(port, requests // clients, bad)) for _ in range(clients)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        elapsed, spent = time.perf_counter() - start, process_tree_cpu(proc.pid) - cpu
        if bad:
            raise SystemExit(f"{app}: {len(bad)} replies were not the whole page (statuses {sorted(set(bad))})")
        return 1e3 * spent / (requests // clients * clients), requests / elapsed
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--requests", type=int, default=4000)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="vpl-wsgi-body-") as directory:
        Path(directory, "bench_apps.py").write_text(APPS)
        runs = {"as_iterable": [], "as_list": []}
        for _ in range(args.rounds):
            for app in runs:
                runs[app].append(one_round(directory, app, args.requests))
    print(f"granian 1 worker x 2 threads, {args.requests} requests per round x {args.rounds} rounds, "
          f"4 keep-alive clients on loopback; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    median = {app: (statistics.median(ms for ms, _ in r), statistics.median(rps for _, rps in r)) for app, r in runs.items()}
    for app, r in runs.items():
        rounds = ", ".join(f"{ms:.3f}" for ms, _ in r)
        print(f"  {app}: {median[app][0]:.3f} ms server CPU/request (rounds {rounds}), {median[app][1]:.0f} req/s")
    (base_ms, base_rps), (list_ms, list_rps) = median["as_iterable"], median["as_list"]
    print(f"baseline (the iterable Django returns) / list: {base_ms / list_ms:.2f}x the CPU per request, "
          f"{base_ms - list_ms:+.3f} ms; throughput {list_rps / base_rps:.2f}x")


if __name__ == "__main__":
    sys.exit(main())
