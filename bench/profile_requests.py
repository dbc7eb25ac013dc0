"""cProfile of the rater requests: the trial page, the answer submit and the media request, in process.

Simulated raters (evalsite.studies.simulate, Django's test client with CSRF enforced) take full sessions
of a SYNTHETIC paper-sized preference study; every request runs the whole middleware stack. Prints per
request kind the median thread CPU time (profiler off), the statements each ran, and the profile's top
lines (profiler on, in a second pass). The database is a fresh SQLite file under a temporary VPL_VAR, or
the PostgreSQL database DATABASE_URL names, which is dropped and created afresh (name a scratch database),
then migrated and filled. Also printed: Python function calls per request, which vary less with the
machine's load than CPU time does.

    PYTHONPATH=. .venv/bin/python bench/profile_requests.py [--raters 4] [--top 12] [--sort cumulative]
    DATABASE_URL=postgres://postgres@127.0.0.1:5432/vpl_profile PYTHONPATH=. .venv/bin/python bench/profile_requests.py
"""
import argparse
import cProfile
import io
import json
import os
import pstats
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

KINDS = ("page", "submit", "media")


def fresh_postgres_database(url):
    """Drop and create the PostgreSQL database the URL names, so every run starts from the same empty state."""
    if not url.startswith(("postgres://", "postgresql://")):
        return
    import dj_database_url
    import psycopg

    s = dj_database_url.parse(url)
    with psycopg.connect(host=s["HOST"] or "127.0.0.1", port=s["PORT"] or 5432, user=s["USER"] or None,
                         password=s["PASSWORD"] or None, dbname="postgres", autocommit=True) as admin:
        admin.execute(f'DROP DATABASE IF EXISTS "{s["NAME"]}"')
        admin.execute(f'CREATE DATABASE "{s["NAME"]}"')


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--raters", type=int, default=4)
    parser.add_argument("--top", type=int, default=12)
    parser.add_argument("--sort", choices=("tottime", "cumulative"), default="tottime",
                        help="order the profile's lines by own time (default) or by time including callees")
    args = parser.parse_args()
    var = tempfile.mkdtemp(prefix="vpl-profile-")
    os.environ.setdefault("VPL_VAR", var)
    os.environ.setdefault("DATABASE_URL", f"sqlite:///{var}/profile.sqlite3")
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
    os.environ.setdefault("VPL_ALLOW_INSECURE_KEY", "1")
    fresh_postgres_database(os.environ["DATABASE_URL"])
    import django

    django.setup()
    import numpy as np
    from django.conf import settings
    from django.core.management import call_command
    from django.db import connection
    from django.test.utils import CaptureQueriesContext

    from evalsite.studies.models import Study
    from evalsite.studies.simulate import ClientDriver, EffectModel, StimulusConditions, run_rater
    from tests.studies.factories import make_stimulus_set

    call_command("migrate", verbosity=0)
    video = Path(var) / "video.mp4"
    video.write_bytes(np.random.default_rng(0).bytes(60_000))
    make_stimulus_set("profile", video=video, root=settings.STIMULI_ROOT, speakers=5, sentences=5)
    call_command("create_paper_studies", "--stimulus-set", "profile", "--prefix", "profile", "--no-attention",
                 "--practice", "0", verbosity=0, stdout=io.StringIO())
    study = Study.objects.get(slug="profile-preference")
    conditions = StimulusConditions(study)
    cpu = {kind: [] for kind in KINDS}
    statements = {kind: [] for kind in KINDS}
    profiles = {kind: cProfile.Profile() for kind in KINDS}
    profiled = dict.fromkeys(KINDS, 0)

    class Driver(ClientDriver):
        """Times each request by kind; with ``profile`` on, runs it under that kind's profiler instead."""
        profile = False

        def _run(self, kind, call):
            if self.profile and kind in profiles:
                profiled[kind] += 1
                profiles[kind].enable()
                try:
                    return call()
                finally:
                    profiles[kind].disable()
            with CaptureQueriesContext(connection) as captured:
                start = time.thread_time()
                reply = call()
                if kind in cpu:
                    cpu[kind].append(time.thread_time() - start)
            if kind in statements:
                statements[kind].append([q["sql"].split()[0] for q in captured.captured_queries])
            return reply

        def get(self, path):
            reply = self._run("page" if path.startswith("/r/") else "other", lambda: self.client.get(path))
            if reply.status_code in (301, 302):
                return self.get(reply["Location"])
            page = reply.content.decode()
            for media in re.findall(r'<video class="stimulus" src="([^"]+)"', page)[:1]:
                served = self._run("media", lambda: self.client.get(media, headers={"Range": "bytes=0-"}))
                b"".join(served.streaming_content) if served.streaming else served.content
            return reply.status_code, page

        def post_form(self, path, data):
            reply = self._run("other", lambda: self.client.post(path, data))
            if reply.status_code in (301, 302):
                return self.get(reply["Location"])
            return reply.status_code, reply.content.decode()

        def post_json(self, path, body, csrf):
            reply = self._run("submit", lambda: self.client.post(
                path, json.dumps(body), content_type="application/json", headers={"X-CSRFToken": csrf}))
            return reply.status_code, reply.content.decode()

    for profile in (False, True):
        Driver.profile = profile
        for i in range(args.raters):
            run = run_rater(Driver(), f"/s/{study.code}/", f"profile-{int(profile)}-{i}", EffectModel(),
                            np.random.default_rng(i), conditions)
            if run.state not in ("done", "on_break"):
                raise SystemExit(f"rater {i} ended {run.state}: {run.errors[:2]}")
    print(f"{connection.vendor}: {args.raters} raters, full preference sessions (SYNTHETIC stimuli), in process; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for kind in KINDS:
        seen = [tuple(s) for s in statements[kind]]
        common = max(set(seen), key=seen.count)
        print(f"{kind}: {len(cpu[kind])} requests, median {1e3 * statistics.median(cpu[kind]):.2f} ms thread CPU; "
              f"statements (most common): {' '.join(common)}")
    for kind in KINDS:
        out = io.StringIO()
        stats = pstats.Stats(profiles[kind], stream=out)
        stats.strip_dirs().sort_stats(args.sort).print_stats(args.top)
        lines = [line for line in out.getvalue().splitlines() if line.strip()]
        start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("ncalls"))
        # function calls do not vary with the machine's load as CPU times do: a steadier yardstick
        print(f"\n{kind}: {stats.total_calls / profiled[kind]:.0f} Python function calls per request")
        print(f"{kind}, top {args.top} by {'own time' if args.sort == 'tottime' else 'time with callees'} (profiler on):")
        print("\n".join(lines[start:start + args.top + 1]))


if __name__ == "__main__":
    sys.exit(main())
