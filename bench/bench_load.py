"""Load: N simulated raters take full sessions at once over HTTP against gunicorn, on SQLite and PostgreSQL.

Prints throughput and p50/p95/p99 latency of the trial page and of submit, then checks that every
answer sent was stored exactly once. Loopback only; bounded by the raters' trial lists.
The baseline, named in the output, is the issue's target: p95 submit under 50 ms at 200 raters on
PostgreSQL. The client threads share the server's CPU, so the figures include the client's own cost.

    PYTHONPATH=. .venv/bin/python bench/bench_load.py [--raters 200] [--db sqlite,postgres] [--study preference]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TARGET_P95_SUBMIT_MS = 50.0


def child(args):
    """Runs with DATABASE_URL set: migrate, register a paper-sized set, serve, load, verify."""
    import django

    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
    django.setup()
    from django.core.management import call_command
    from django.db import connection

    from deploy.process import database_url, running
    from evalsite.studies.models import Response, Study
    from evalsite.studies.simulate import EffectModel, HttpDriver, run_rater
    from stimuli.models import Stimulus
    from tests.studies.factories import make_stimulus_set

    call_command("migrate", verbosity=0)
    make_stimulus_set("load", speakers=5, sentences=5)
    call_command("create_paper_studies", "--stimulus-set", "load", "--no-attention", "--practice", "0", verbosity=0)
    study = Study.objects.get(slug=f"paper-{args.study}")
    conditions = dict(Stimulus.objects.values_list("id", "condition"))
    latencies = {"page": [], "submit": []}

    class TimedDriver(HttpDriver):
        def __init__(self, url, rng):
            super().__init__(url)
            self.rng = rng

        def _timed(self, kind, call, *a):
            t0 = time.perf_counter()
            out = call(*a)
            latencies[kind].append((time.perf_counter() - t0) * 1000)
            return out

        def get(self, path):
            return self._timed("page", super().get, path)

        def post_json(self, path, body, csrf):
            if args.think:  # watching the video and answering, before the submit
                time.sleep(args.think * self.rng.uniform(0.5, 1.5))
            return self._timed("submit", super().post_json, path, body, csrf)

    env = {"DATABASE_URL": database_url(connection.settings_dict), "DEBUG": "0", "VPL_ALLOW_INSECURE_KEY": "1",
           # every simulated rater enters from loopback: lift the per-address entry limit above N
           "VPL_ENTRY_RATE_PER_MINUTE": str(max(120, 2 * args.raters))}
    with running(env, workers=args.workers) as server:
        def one(i):
            rng = np.random.default_rng([args.seed, i])
            driver = TimedDriver(server.url, np.random.default_rng([args.seed, i, 1]))
            return run_rater(driver, f"/s/{study.code}/", f"load-{i}", EffectModel(), rng, conditions)

        t0 = time.perf_counter()
        with ThreadPoolExecutor(args.raters) as pool:
            runs = list(pool.map(one, range(args.raters)))
        wall = time.perf_counter() - t0

    sent = [(trial, key) for run in runs for trial, key in run.answers]
    stored = list(Response.objects.filter(trial__rater__study=study).values_list("trial_id", "key"))
    stored_keys = {t: str(k) for t, k in stored}
    result = {
        "db": connection.vendor, "raters": args.raters, "think_s": args.think, "workers": args.workers, "study": args.study,
        "finished": sum(r.state == "done" for r in runs), "errors": sum(len(r.errors) for r in runs),
        "requests": sum(map(len, latencies.values())), "wall_s": wall,
        "answers_sent": len(sent), "answers_stored": len(stored),
        "stored_exactly_once": len(stored) == len(stored_keys) == len(sent) and all(stored_keys.get(t) == k for t, k in sent),
    }
    result["throughput_rps"] = result["requests"] / wall
    for kind, values in latencies.items():
        for q in (50, 95, 99):
            result[f"{kind}_p{q}_ms"] = float(np.percentile(values, q)) if values else float("nan")
    print("RESULT " + json.dumps(result))


def run_one(db, args):
    env = {**os.environ, "VPL_ALLOW_INSECURE_KEY": "1", "PYTHONPATH": str(ROOT)}
    with tempfile.TemporaryDirectory() as var:
        env["VPL_VAR"] = var
        if db == "sqlite":
            env["DATABASE_URL"] = f"sqlite:///{var}/load.sqlite3"
        else:
            name = f"vpl_load_{os.getpid()}"
            env["PGOPTIONS"] = "--client-min-messages=warning"
            for sql in (f"DROP DATABASE IF EXISTS {name}", f"CREATE DATABASE {name}"):
                subprocess.run(["psql", "-h", "127.0.0.1", "-U", "postgres", "-qc", sql], env=env, check=True)
            env["DATABASE_URL"] = f"postgres://postgres@127.0.0.1:5432/{name}"
        cmd = [sys.executable, __file__, "--child", "--raters", str(args.raters), "--workers", str(args.workers),
               "--study", args.study, "--seed", str(args.seed), "--think", str(args.think)]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if db != "sqlite":
            subprocess.run(["psql", "-h", "127.0.0.1", "-U", "postgres", "-qc", f"DROP DATABASE IF EXISTS {name}"], env=env)
    lines = [line for line in out.stdout.splitlines() if line.startswith("RESULT ")]
    if out.returncode or not lines:
        raise SystemExit(f"{db} run failed:\n{out.stderr[-3000:]}")
    return json.loads(lines[-1][len("RESULT "):])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--raters", type=int, default=200)
    parser.add_argument("--workers", type=int, default=3, help="gunicorn workers (2-4)")
    parser.add_argument("--db", default="sqlite,postgres")
    parser.add_argument("--study", choices=["rating", "preference"], default="preference")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--think", type=float, default=0.0,
                        help="mean seconds a rater spends on a trial before submitting (0: closed loop, no pause)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args)
    pace = f"think time {args.think:g} s per trial" if args.think else "no think time (closed loop: each rater sends as fast as the server answers)"
    print(f"{args.raters} raters, full {args.study} sessions, {pace}, gunicorn {args.workers} workers x 4 threads, loopback")
    print(f"baseline: the issue's target p95 submit < {TARGET_P95_SUBMIT_MS:.0f} ms at 200 raters on PostgreSQL")
    header = f"{'db':<10}{'req/s':>8}{'page p50':>10}{'p95':>8}{'p99':>8}{'submit p50':>12}{'p95':>8}{'p99':>8}{'p95/target':>12}  exactly-once"
    print(header)
    for db in args.db.split(","):
        r = run_one(db, args)
        print(f"{r['db']:<10}{r['throughput_rps']:>8.0f}{r['page_p50_ms']:>10.1f}{r['page_p95_ms']:>8.1f}{r['page_p99_ms']:>8.1f}"
              f"{r['submit_p50_ms']:>12.1f}{r['submit_p95_ms']:>8.1f}{r['submit_p99_ms']:>8.1f}"
              f"{r['submit_p95_ms'] / TARGET_P95_SUBMIT_MS:>12.2f}  {r['stored_exactly_once']} "
              f"({r['answers_stored']}/{r['answers_sent']} answers, {r['finished']}/{r['raters']} finished, {r['errors']} errors)")


if __name__ == "__main__":
    main()
