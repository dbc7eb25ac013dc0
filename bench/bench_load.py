"""Load: what a rater request costs the server, and how many raters it carries, on SQLite and PostgreSQL.

Per database, the site's WSGI server (granian, deploy/web_server.py: 3 workers x 2 threads, access log on)
on loopback, a paper-sized
preference study (SYNTHETIC stimulus set of 60 kB files), and these phases:

  1. server CPU per request: the server processes' CPU time (main process, workers and reaped workers, from
     /proc) over a run of one endpoint, divided by its requests: the trial page, the answer submit, the
     media request, and the framework's floor measured the same way: a bare view returning a constant and
     a bare view doing one INSERT (evalsite/bench_views.py, mounted only with VPL_BENCH_VIEWS=1), in four
     rounds of the floors then the endpoints; each figure is its lowest round, and each endpoint's ratio
     to the one-INSERT floor is the median over rounds of its ratio to the floor of its own round;
  2. closed loop: --closed raters answer --closed-trials trials each as fast as the server replies;
  3. paced: --paced raters spend --think s (x U(0.5, 1.5)) on each of --paced-trials trials, arriving
     spread over one think time; latency percentiles of the trial page and the submit;
  4. every answer the server acknowledged is stored exactly once, with its idempotency key.

Baseline: the same closed loop against the server of the commit before issue 14 (--baseline-commit, a git
worktree with its own migrations, study and gunicorn configuration: 3 workers x 4 threads), in the same
invocation. The client (one asyncio event loop for every rater) shares the 2 cores with the server:
closed-loop figures include the client's own cost, printed beside them; the CPU-per-request figures do
not (they count the server's processes only).

    PYTHONPATH=. .venv/bin/python bench/bench_load.py [--db sqlite,postgres] [--no-baseline]
"""
import argparse
import asyncio
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TARGET_PAGE_SUBMIT_CPU_MS = 2.5
TARGET_FLOOR_RATIO = 2.0
TARGET_P95_SUBMIT_MS = 50.0
TARGET_THROUGHPUT_X = 5.0
ENDPOINT_ROUNDS = 4
ENDPOINTS = ("page", "submit", "media")
ISSUE_THROUGHPUT_RPS = 154.0
BASELINE_COMMIT = "3378ccc"   # main when issue 14 was filed
CSRF_COOKIE = re.compile(r"csrftoken=([A-Za-z0-9]+)")
CSRF_INPUT = re.compile(r'name="csrfmiddlewaretoken" value="([^"]+)"')
TRIAL_DATA = re.compile(r'<script type="application/json" id="trial-data">(.*?)</script>', re.S)


def clock_ticks():
    return os.sysconf("SC_CLK_TCK")


def process_tree_cpu(master_pid):
    """CPU seconds of a server: the main process's own and reaped children's time plus each live worker's."""
    def stat(pid):
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        return fields   # fields[0] is the state; utime is [11], stime [12], cutime [13], cstime [14]

    master = stat(master_pid)
    total = sum(int(v) for v in master[11:15])
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = stat(entry)
            except OSError:
                continue
            if int(fields[1]) == master_pid:   # ppid
                total += int(fields[11]) + int(fields[12])
    return total / clock_ticks()


class Client:
    """One rater's browser: a keep-alive HTTP/1.1 connection, the CSRF cookie, and a resend of the same
    request (same idempotency key) when the connection drops, as the trial page's script does.

    asyncio streams, one event loop for every rater: sixty client threads in one process spent as much CPU
    on the GIL and http.client's header parsing as the server spent serving them, on the same two cores.
    """

    def __init__(self, port):
        self.port = port
        self.reader = self.writer = None
        self.cookie = ""

    async def request(self, method, path, body=None, headers=None, attempts=5):
        headers = {"Host": f"127.0.0.1:{self.port}", **(headers or {}),
                   **({"Cookie": self.cookie} if self.cookie else {})}
        payload = body.encode() if isinstance(body, str) else (body or b"")
        if payload or method == "POST":
            headers["Content-Length"] = str(len(payload))
        head = f"{method} {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in headers.items()) + "\r\n"
        message = head.encode("latin-1") + payload
        for attempt in range(attempts):
            try:
                if self.writer is None:
                    self.reader, self.writer = await asyncio.open_connection("127.0.0.1", self.port)
                self.writer.write(message)
                return await asyncio.wait_for(self._response(), 60)
            except (OSError, EOFError, ValueError, asyncio.IncompleteReadError, asyncio.TimeoutError):
                self.close()
                if attempt == attempts - 1:
                    raise
                await asyncio.sleep(0.1 * 2 ** attempt)

    async def _response(self):
        head = (await self.reader.readuntil(b"\r\n\r\n")).decode("latin-1").split("\r\n")
        status = int(head[0].split(" ", 2)[1])
        fields = {}
        for line in head[1:]:
            if line:
                name, _, value = line.partition(":")
                fields.setdefault(name.strip().lower(), []).append(value.strip())
        if "content-length" in fields:
            data = await self.reader.readexactly(int(fields["content-length"][0]))
        elif "chunked" in fields.get("transfer-encoding", [""])[0].lower():
            parts = []
            while size := int((await self.reader.readuntil(b"\r\n")).split(b";")[0], 16):
                parts.append(await self.reader.readexactly(size))
                await self.reader.readexactly(2)
            await self.reader.readuntil(b"\r\n")
            data = b"".join(parts)
        else:
            data = await self.reader.read()
            fields["connection"] = ["close"]
        for value in fields.get("set-cookie", []):
            cookie = CSRF_COOKIE.search(value)
            if cookie:
                self.cookie = f"csrftoken={cookie.group(1)}"
        if fields.get("connection", [""])[0].lower() == "close":
            self.close()
        return status, data

    def close(self):
        if self.writer is not None:
            self.writer.close()
            self.reader = self.writer = None


def fetch(port, method, path, attempts=5):
    """One request from a fresh connection, outside any event loop: (status, body)."""
    async def go():
        client = Client(port)
        try:
            return await client.request(method, path, attempts=attempts)
        finally:
            client.close()
    return asyncio.run(go())


class Recorder:
    def __init__(self):
        self.lock = threading.Lock()
        self.latency = {"page": [], "submit": []}
        self.acknowledged = []   # (trial id, key) of answers the server said it stored
        self.errors = []

    def add(self, kind, ms):
        with self.lock:
            self.latency[kind].append(ms)


def answer_body(page):
    """A preference answer for the trial on ``page`` (a fresh idempotency key)."""
    return {"key": str(uuid.uuid4()), "played_to_end": True, "response_time_ms": 2400, "page_time_ms": 5400,
            "log": [{"t": 0, "type": "play"}, {"t": 1000, "type": "ended"}],
            "side": "left" if len(page) % 2 else "right"}


async def take_trials(client, token, n, rec, think=0.0, rng=None):
    """Trial page, (think), submit; n times or until the rater has no trial left."""
    for _ in range(n):
        t0 = time.perf_counter()
        status, page = await client.request("GET", f"/r/{token}/")
        rec.add("page", 1e3 * (time.perf_counter() - t0))
        page = page.decode()
        data = TRIAL_DATA.search(page)
        if status != 200 or not data:
            if status != 200:
                rec.errors.append(("page", status))
            return
        csrf = CSRF_INPUT.search(page).group(1)
        trial = json.loads(data.group(1))
        if think:
            await asyncio.sleep(think * rng.uniform(0.5, 1.5))
        body = answer_body(page)
        t0 = time.perf_counter()
        status, reply = await client.request("POST", trial["answer_url"], json.dumps(body),
                                       {"Content-Type": "application/json", "X-CSRFToken": csrf})
        rec.add("submit", 1e3 * (time.perf_counter() - t0))
        if status in (200, 201):
            with rec.lock:
                rec.acknowledged.append((trial["trial"], body["key"]))
        else:
            rec.errors.append(("submit", status, reply[:200]))


def cpu_phase(server_pid, port, jobs, threads=4):
    """Run ``jobs`` (coroutine functions taking a Client) on ``threads`` connections at once; server CPU ms
    per job."""
    clients = [Client(port) for _ in range(threads)]
    chunks = [jobs[i::threads] for i in range(threads)]

    async def go():
        async def lane(client, chunk):
            for job in chunk:
                await job(client)
        await asyncio.gather(*(lane(c, chunk) for c, chunk in zip(clients, chunks)))
        for c in clients:
            c.close()

    before = process_tree_cpu(server_pid)
    asyncio.run(go())
    spent = process_tree_cpu(server_pid) - before
    return 1e3 * spent / len(jobs)


def rater_loop(server_pid, port, tokens, trials, think, seed, rec):
    """Every rater in ``tokens`` takes ``trials`` trials at once (think 0: a closed loop); the figures."""
    local = Recorder()

    async def one(i):
        rng = np.random.default_rng([seed, i])
        if think:
            await asyncio.sleep(think * rng.uniform(0, 1))   # arrivals spread over one think time
        client = Client(port)
        try:
            await take_trials(client, tokens[i], trials, local, think, rng)
        finally:
            client.close()

    async def everyone():
        await asyncio.gather(*(one(i) for i in range(len(tokens))))

    before, t0, own = process_tree_cpu(server_pid), time.perf_counter(), time.process_time()
    asyncio.run(everyone())
    wall, spent = time.perf_counter() - t0, process_tree_cpu(server_pid) - before
    own = time.process_time() - own
    rec.acknowledged += local.acknowledged
    rec.errors += local.errors
    requests = sum(map(len, local.latency.values()))
    out = {"raters": len(tokens), "trials": trials, "think_s": think, "requests": requests, "wall_s": wall,
           "throughput_rps": requests / wall, "server_cpu_ms_per_request": 1e3 * spent / requests,
           "client_cpu_ms_per_request": 1e3 * own / requests, "errors": len(local.errors)}
    for kind, values in local.latency.items():
        for q in (50, 95, 99):
            out[f"{kind}_p{q}_ms"] = float(np.percentile(values, q)) if values else float("nan")
    return out


# Run with the baseline commit's code on PYTHONPATH: its own migrations, stimulus set, study and raters.
BASELINE_SETUP = """
import json, os, django
os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
django.setup()
from django.core.management import call_command
from django.utils import timezone
from evalsite.studies.assignment import admit
from evalsite.studies.models import TRIALS, Rater, Study
from tests.studies.factories import make_stimulus_set
call_command("migrate", verbosity=0)
make_stimulus_set("load", speakers=5, sentences=5)
call_command("create_paper_studies", "--stimulus-set", "load", "--no-attention", "--practice", "0", verbosity=0)
study = Study.objects.get(slug="paper-preference")
tokens = [admit(study, "prolific:closed-%d" % i)[0].token for i in range(int(os.environ["BENCH_RATERS"]))]
Rater.objects.filter(study=study).update(state=TRIALS, consented_at=timezone.now())
print("TOKENS " + json.dumps(tokens))
"""


def child(args):
    """Runs with DATABASE_URL set: migrate, build the study, serve, measure, verify."""
    import django

    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
    django.setup()
    from django.conf import settings
    from django.core.management import call_command
    from django.db import connection
    from django.urls import reverse
    from django.utils import timezone

    from deploy.process import Server, database_url
    from evalsite.studies.assignment import admit
    from evalsite.studies.models import TRIALS, Rater, Response, Study, Trial
    from stimuli.models import Stimulus
    from tests.studies.factories import make_stimulus_set

    started = time.perf_counter()
    call_command("migrate", verbosity=0)
    video = Path(settings.VAR_DIR) / "bench.mp4"
    video.write_bytes(np.random.default_rng(0).bytes(60_000))
    make_stimulus_set("load", video=video, root=settings.STIMULI_ROOT, speakers=5, sentences=5)
    call_command("create_paper_studies", "--stimulus-set", "load", "--no-attention", "--practice", "0", verbosity=0)
    study = Study.objects.get(slug="paper-preference")
    groups = {"cpu": args.cpu_raters, "closed": args.closed, "paced": args.paced}
    tokens = {}
    for group, n in groups.items():
        tokens[group] = [admit(study, f"prolific:{group}-{i}")[0].token for i in range(n)]
    Rater.objects.filter(study=study).update(state=TRIALS, consented_at=timezone.now())
    media = [reverse("stimulus_media", args=[sid]) for sid in Stimulus.objects.values_list("id", flat=True)]
    order = {}
    for token, trial_id in Trial.objects.filter(rater__token__in=tokens["cpu"], session=1).order_by("index").values_list(
            "rater__token", "id"):
        order.setdefault(token, []).append(trial_id)
    rec = Recorder()
    result = {"db": connection.vendor, "setup_s": time.perf_counter() - started}

    env = {"DATABASE_URL": database_url(connection.settings_dict), "DEBUG": "0", "VPL_ALLOW_INSECURE_KEY": "1",
           "VPL_BENCH_VIEWS": "1", "VPL_WEB_ACCESSLOG": "1"}
    server = Server(env, workers=args.workers).start()
    try:
        pid = server.proc.pid
        cookie_page = {}

        async def warm_up():
            warm = [Client(server.port) for _ in range(8)]
            for i in range(48):   # every worker thread imports, compiles templates and connects once
                await warm[i % 8].request("GET", "/bench/constant")
                await warm[i % 8].request("GET", f"/r/{tokens['cpu'][i % len(tokens['cpu'])]}/")
                await warm[i % 8].request("GET", media[i % len(media)], headers={"Range": "bytes=0-"})
            for token in tokens["cpu"]:
                status, page = await warm[0].request("GET", f"/r/{token}/")
                cookie_page[token] = (warm[0].cookie, CSRF_INPUT.search(page.decode()).group(1))
            for c in warm:
                c.close()

        asyncio.run(warm_up())

        def get(path, headers=None):
            async def job(c):
                status, _ = await c.request("GET", path, headers=headers)
                if status not in (200, 206):
                    rec.errors.append((path, status))
            return job

        def submit(token, trial_id):
            async def job(c):
                c.cookie, csrf = cookie_page[token]
                body = answer_body(token)
                status, reply = await c.request("POST", reverse("rater_answer", args=[token, trial_id]), json.dumps(body),
                                          {"Content-Type": "application/json", "X-CSRFToken": csrf})
                if status in (200, 201):
                    with rec.lock:
                        rec.acknowledged.append((trial_id, body["key"]))
                else:
                    rec.errors.append(("submit", status, reply[:200]))
            return job

        n = args.requests
        per_rater = -(-n // len(tokens["cpu"]))
        first_session = min(len(trial_ids) for trial_ids in order.values())
        if per_rater * ENDPOINT_ROUNDS > first_session:
            raise SystemExit(f"--cpu-raters {len(tokens['cpu'])}: {ENDPOINT_ROUNDS} rounds of {per_rater} answers "
                             f"each need {per_rater * ENDPOINT_ROUNDS} trials a rater, the study has {first_session}")
        # Rounds of floors and endpoints back to back, so that each endpoint's ratio is taken against the
        # floor measured seconds before it: a shared machine's speed drifts over a run by more than the
        # endpoints differ (the floors moved 1.3-2.4 ms between runs). Round r answers each rater's trials
        # r * per_rater onwards, in order, interleaved across raters.
        rounds = []
        for r in range(ENDPOINT_ROUNDS):
            spent = {"floor_constant": cpu_phase(pid, server.port, [get("/bench/constant")] * (n // 2)),
                     "floor_insert": cpu_phase(pid, server.port, [get(f"/bench/insert/{study.pk}")] * (n // 2))}
            spent["page"] = cpu_phase(pid, server.port, [get(f"/r/{tokens['cpu'][i % len(tokens['cpu'])]}/")
                                                         for i in range(n)])
            jobs = [submit(t, order[t][j]) for j in range(r * per_rater, (r + 1) * per_rater)
                    for t in tokens["cpu"]][:n]
            spent["submit"] = cpu_phase(pid, server.port, jobs, threads=min(4, len(tokens["cpu"])))
            spent["media"] = cpu_phase(pid, server.port, [get(media[i % len(media)], {"Range": "bytes=0-"})
                                                          for i in range(n)])
            rounds.append(spent)
        # the least disturbed round for each figure (a shared machine only ever adds time), and each
        # endpoint's ratio to its own round's floor, the median over rounds
        cpu = {kind: min(spent[kind] for spent in rounds) for kind in rounds[0]}
        cpu.update({f"{kind}_ratio": float(np.median([spent[kind] / spent["floor_insert"] for spent in rounds]))
                    for kind in ENDPOINTS})
        cpu["rounds"] = rounds
        result["cpu_ms"] = cpu

        result["closed"] = rater_loop(pid, server.port, tokens["closed"], args.closed_trials, 0.0, args.seed, rec)
        result["paced"] = rater_loop(pid, server.port, tokens["paced"], args.paced_trials, args.think, args.seed, rec)
    finally:
        server.stop()
    stored = dict(Response.objects.filter(trial__rater__study=study).values_list("trial_id", "key"))
    sent = rec.acknowledged
    result.update({
        "errors": len(rec.errors), "error_sample": [str(e)[:200] for e in rec.errors[:3]],
        "answers_acknowledged": len(sent), "answers_stored": len(stored),
        "stored_exactly_once": len(stored) == len(sent) == len({t for t, _ in sent})
        and all(str(stored.get(t)) == k for t, k in sent),
        "total_s": time.perf_counter() - started,
    })
    print("RESULT " + json.dumps(result))


def database_env(db, var, name):
    env = {**os.environ, "VPL_ALLOW_INSECURE_KEY": "1", "VPL_VAR": var, "PGOPTIONS": "--client-min-messages=warning"}
    if db == "sqlite":
        env["DATABASE_URL"] = f"sqlite:///{var}/load.sqlite3"
    else:
        for sql in (f"DROP DATABASE IF EXISTS {name}", f"CREATE DATABASE {name}"):
            subprocess.run(["psql", "-h", "127.0.0.1", "-U", "postgres", "-qc", sql], env=env, check=True)
        env["DATABASE_URL"] = f"postgres://postgres@127.0.0.1:5432/{name}"
    return env


def drop_database(db, env, name):
    if db != "sqlite":
        subprocess.run(["psql", "-h", "127.0.0.1", "-U", "postgres", "-qc", f"DROP DATABASE IF EXISTS {name}"], env=env)


def run_child(cmd, env, what):
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    lines = [line for line in out.stdout.splitlines() if line.startswith("RESULT ")]
    if out.returncode or not lines:
        raise SystemExit(f"{what} failed:\n{out.stderr[-3000:]}")
    return json.loads(lines[-1][len("RESULT "):])


def run_one(db, args):
    name = f"vpl_load_{os.getpid()}"
    with tempfile.TemporaryDirectory() as var:
        env = {**database_env(db, var, name), "PYTHONPATH": str(ROOT)}
        cmd = [sys.executable, __file__, "--child", "--workers", str(args.workers), "--seed", str(args.seed),
               "--requests", str(args.requests), "--cpu-raters", str(args.cpu_raters), "--closed", str(args.closed),
               "--closed-trials", str(args.closed_trials), "--paced", str(args.paced),
               "--paced-trials", str(args.paced_trials), "--think", str(args.think)]
        try:
            return run_child(cmd, env, f"{db} run")
        finally:
            drop_database(db, env, name)


def run_baseline(commit, db, args):
    """The closed loop (same client, raters and trials as this tree's run) against ``commit``'s server:
    a git worktree of it, its own migrations, study and gunicorn configuration."""
    from deploy.process import free_port

    name = f"vpl_load_{os.getpid()}_baseline"
    with tempfile.TemporaryDirectory() as tmp:
        old_root = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(old_root), commit], check=True)
        env = {**database_env(db, tmp, name), "PYTHONPATH": str(old_root), "DEBUG": "0",
               "BENCH_RATERS": str(args.closed)}
        proc = None
        try:
            out = subprocess.run([sys.executable, "-c", BASELINE_SETUP], env=env, cwd=old_root, capture_output=True,
                                 text=True)
            lines = [line for line in out.stdout.splitlines() if line.startswith("TOKENS ")]
            if out.returncode or not lines:
                raise SystemExit(f"baseline setup ({commit}, {db}) failed:\n{out.stderr[-3000:]}")
            tokens = json.loads(lines[-1][len("TOKENS "):])
            port = free_port()
            log = open(Path(tmp) / "gunicorn.log", "wb")
            proc = subprocess.Popen(
                [sys.executable, "-m", "gunicorn", "-c", str(old_root / "deploy" / "gunicorn.conf.py")], cwd=old_root,
                env={**env, "GUNICORN_BIND": f"127.0.0.1:{port}", "GUNICORN_WORKERS": str(args.workers),
                     "GUNICORN_THREADS": "4", "GUNICORN_ACCESSLOG": str(Path(tmp) / "access.log")},
                stdout=subprocess.DEVNULL, stderr=log, start_new_session=True)
            for _ in range(300):
                try:
                    if fetch(port, "GET", "/health/", attempts=1)[0] == 200:
                        break
                except (OSError, EOFError, ValueError, asyncio.IncompleteReadError):
                    time.sleep(0.2)
            for i in range(48):   # as for this tree's server: every worker thread warm before timing
                fetch(port, "GET", f"/r/{tokens[i % len(tokens)]}/")
            rec = Recorder()
            result = rater_loop(proc.pid, port, tokens, args.closed_trials, 0.0, args.seed, rec)
            result["acknowledged"] = len(rec.acknowledged)
            return result
        finally:
            if proc is not None:
                os.killpg(proc.pid, 15)
                proc.wait(30)
            drop_database(db, env, name)
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old_root)], check=False)


def report(r, args):
    cpu = r["cpu_ms"]
    rounds = cpu["rounds"]

    def runs(kind):
        return "/".join(f"{spent[kind]:.2f}" for spent in rounds)

    print(f"\n{r['db']}: server CPU per request (the server processes' CPU time / requests, {args.requests} each "
          f"endpoint, {args.requests // 2} each floor, in {len(rounds)} rounds of floors then endpoints)")
    print(f"  floor: constant view {cpu['floor_constant']:.2f} ms, one-INSERT view {cpu['floor_insert']:.2f} ms "
          f"(the lowest round; rounds {runs('floor_constant')} and {runs('floor_insert')})")
    for kind in ENDPOINTS:
        target = f", target <= {TARGET_PAGE_SUBMIT_CPU_MS} ms" if kind != "media" else ""
        ratios = "/".join(f"{spent[kind] / spent['floor_insert']:.2f}" for spent in rounds)
        print(f"  {kind:<7}{cpu[kind]:>6.2f} ms{target} (the lowest round; rounds {runs(kind)}); "
              f"{cpu[kind + '_ratio']:.2f}x the one-INSERT floor of its own round, the median of {ratios} "
              f"(target <= {TARGET_FLOOR_RATIO:g}x)")
    for phase in ("closed", "paced"):
        p = r[phase]
        pace = f"{p['think_s']:g} s per trial" if p["think_s"] else "closed loop"
        print(f"  {phase}: {p['raters']} raters x {p['trials']} trials, {pace}: {p['throughput_rps']:.0f} req/s, "
              f"server {p['server_cpu_ms_per_request']:.2f} ms CPU/request (client "
              f"{p['client_cpu_ms_per_request']:.2f} ms); page p50/p95/p99 "
              f"{p['page_p50_ms']:.1f}/{p['page_p95_ms']:.1f}/{p['page_p99_ms']:.1f} ms; submit "
              f"{p['submit_p50_ms']:.1f}/{p['submit_p95_ms']:.1f}/{p['submit_p99_ms']:.1f} ms"
              + (f" (target p95 < {TARGET_P95_SUBMIT_MS:g} ms)" if phase == "paced" else ""))
    print(f"  exactly once: {r['stored_exactly_once']} ({r['answers_stored']} stored / {r['answers_acknowledged']} "
          f"acknowledged, {r['errors']} errors{': ' + '; '.join(r['error_sample']) if r['errors'] else ''}); "
          f"{r['total_s']:.0f} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--db", default="sqlite,postgres")
    parser.add_argument("--workers", type=int, default=3, help="server workers (granian: 2 threads each; the baseline's gunicorn: 4)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--requests", type=int, default=400, help="requests per endpoint in the CPU phase")
    parser.add_argument("--cpu-raters", type=int, default=80,
                        help="raters whose pages and answers the CPU phase measures (each answers "
                             "requests / cpu-raters trials per round, within its first session)")
    parser.add_argument("--closed", type=int, default=60, help="raters in the closed loop")
    parser.add_argument("--closed-trials", type=int, default=10)
    parser.add_argument("--paced", type=int, default=200, help="raters in the paced run")
    parser.add_argument("--paced-trials", type=int, default=3)
    parser.add_argument("--think", type=float, default=8.0, help="mean seconds per trial in the paced run")
    parser.add_argument("--baseline-commit", default=BASELINE_COMMIT)
    parser.add_argument("--baseline-db", default="sqlite", help="databases for the baseline closed loop")
    parser.add_argument("--no-baseline", action="store_true")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args)
    t0 = time.perf_counter()
    load = os.getloadavg()
    print(f"granian {args.workers} workers x 2 threads (baseline: gunicorn {args.workers} x 4), loopback; SYNTHETIC preference study; load average "
          f"{load[0]:.1f} at start on {os.cpu_count()} cores")
    results = {}
    for db in args.db.split(","):
        results[db] = run_one(db, args)
        report(results[db], args)
    if not args.no_baseline:
        for db in args.baseline_db.split(","):
            old = run_baseline(args.baseline_commit, db, args)
            new = results[db]["closed"]
            print(f"\nbaseline ({db}): commit {args.baseline_commit}'s server, the same closed loop ({args.closed} raters x "
                  f"{args.closed_trials} trials, this client): {old['throughput_rps']:.0f} req/s, "
                  f"{old['server_cpu_ms_per_request']:.2f} ms server CPU/request, submit p95 {old['submit_p95_ms']:.0f} ms "
                  f"({old['errors']} errors); this server {new['throughput_rps']:.0f} req/s, "
                  f"{new['server_cpu_ms_per_request']:.2f} ms/request: {new['throughput_rps'] / old['throughput_rps']:.2f}x "
                  f"the throughput, {old['server_cpu_ms_per_request'] / new['server_cpu_ms_per_request']:.2f}x less CPU "
                  f"per request (target >= {TARGET_THROUGHPUT_X:g}x; the issue measured {ISSUE_THROUGHPUT_RPS:g} req/s)")
    print(f"\nwhole run {time.perf_counter() - t0:.0f} s; load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
