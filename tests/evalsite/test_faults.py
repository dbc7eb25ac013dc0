"""Faults a crowd study meets: a crashed server, a dropped connection, a locked database.

Each test runs the real site under its WSGI server (granian, deploy/web_server.py) on a loopback port against the test database, and checks
afterwards that every answer sent is stored exactly once.
"""
import json
import select
import socket
import sqlite3
import threading
import time
import uuid
from html import unescape

import numpy as np
import pytest
from django.db import connection

from deploy.process import database_url, running
from evalsite.studies.models import Rater, Response
from evalsite.studies.simulate import (
    ACTION, CSRF_INPUT, TRIAL_DATA, EffectModel, HttpDriver, StimulusConditions, run_rater,
)
from tests.studies.factories import make_stimulus_set, make_study

pytestmark = pytest.mark.django_db(transaction=True)


def server_env(**extra):
    return {"DATABASE_URL": database_url(connection.settings_dict), "VPL_ALLOW_INSECURE_KEY": "1",
            "DEBUG": "0", **extra}


@pytest.fixture
def study():
    stimulus_set = make_stimulus_set("faults", speakers=2, sentences=1)
    return make_study(stimulus_set, "rating", practice=0, instructed_per_session=0, repeats=0)


def conditions(study):
    return StimulusConditions(study)


def rate(server, study, pid, steps=2000, seed=0):
    rng = np.random.default_rng(seed)
    return run_rater(HttpDriver(server.url), f"/s/{study.code}/", pid, EffectModel(), rng, conditions(study),
                     max_steps=steps)


def first_trial(server, study, pid):
    """Open the study as a rater and walk to the first trial page: (driver, csrf token, trial data)."""
    driver = HttpDriver(server.url)
    status, page = driver.get(f"/s/{study.code}/?PROLIFIC_PID={pid}")
    while not TRIAL_DATA.search(page):
        action = unescape(ACTION.search(page).group(1))
        status, page = driver.post_form(action, {"csrfmiddlewaretoken": CSRF_INPUT.search(page).group(1), "agree": "yes"})
        assert status == 200, page[:300]
    return driver, CSRF_INPUT.search(page).group(1), json.loads(TRIAL_DATA.search(page).group(1))


def answer_body(key=None):
    return {"key": key or str(uuid.uuid4()), "score": 3.21, "played_to_end": True, "response_time_ms": 900, "log": []}


def test_server_killed_mid_session_resumes_without_losing_answers(study):
    with running(server_env()) as server:
        before = rate(server, study, "crash-1", steps=8)
        assert before.state == "stuck" and len(before.answers) >= 5
        server.kill()
        server.start()
        after = rate(server, study, "crash-1")
    assert after.state == "done", after.errors
    rater = Rater.objects.get(study=study)
    stored = dict(Response.objects.filter(trial__rater=rater).values_list("trial_id", "key"))
    sent = before.answers + after.answers
    assert len(stored) == rater.trials.count() == len(sent)
    assert {t: uuid.UUID(k) for t, k in sent} == stored


def raw_post(sock, session, path, body, headers):
    payload = json.dumps(body).encode()
    cookies = "; ".join(f"{c.name}={c.value}" for c in session.cookies)
    head = "".join(f"{k}: {v}\r\n" for k, v in {**headers, "Cookie": cookies, "Content-Type": "application/json",
                                                  "Content-Length": len(payload), "Host": "127.0.0.1"}.items())
    sock.sendall(f"POST {path} HTTP/1.1\r\n{head}\r\n".encode() + payload)


def send_and_hang_up(server, session, path, body, headers):
    """Send a whole POST over a raw socket, wait until the reply has arrived, and close without reading it.

    The reply is lost on the way back, after the server has done the work. Closing right after sending
    is a different fault (the request is withdrawn): the server may then drop the request unseen, since
    its HTTP layer stops serving a connection the client has closed.
    """
    with socket.create_connection(("127.0.0.1", server.port)) as sock:
        raw_post(sock, session, path, body, headers)
        readable, _, _ = select.select([sock], [], [], 30)
        assert readable, "the server never replied to the first send"


def test_lost_response_is_retried_with_the_same_key_and_stored_once(study):
    with running(server_env()) as server:
        driver, csrf, trial = first_trial(server, study, "net-1")
        body = answer_body()
        headers = {"X-CSRFToken": csrf, "Referer": server.url + "/"}
        send_and_hang_up(server, driver.session, trial["answer_url"], body, headers)
        deadline = time.monotonic() + 20
        while not Response.objects.filter(trial_id=trial["trial"]).exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert Response.objects.filter(trial_id=trial["trial"]).exists(), "the first send never reached the server"
        for _ in range(3):
            reply = driver.session.post(server.url + trial["answer_url"], json=body, headers=headers, timeout=30)
            assert reply.status_code == 200, reply.text
    assert Response.objects.filter(trial_id=trial["trial"]).count() == 1
    assert Response.objects.get(trial_id=trial["trial"]).score == pytest.approx(3.21)


def test_request_withdrawn_as_sent_then_retried_at_once_is_stored_once(study):
    # The connection closes as soon as the request is out: the server may drop it unseen or still be storing
    # it when the retries (same key) arrive; either way one answer is kept, and every retry is acknowledged.
    with running(server_env()) as server:
        driver, csrf, trial = first_trial(server, study, "net-2")
        body = answer_body()
        headers = {"X-CSRFToken": csrf, "Referer": server.url + "/"}
        for _ in range(3):
            with socket.create_connection(("127.0.0.1", server.port)) as sock:
                raw_post(sock, driver.session, trial["answer_url"], body, headers)
        codes = [driver.session.post(server.url + trial["answer_url"], json=body, headers=headers, timeout=30).status_code
                 for _ in range(2)]
    assert codes[0] in (200, 201) and codes[1] == 200
    assert Response.objects.filter(trial_id=trial["trial"]).count() == 1
    assert str(Response.objects.get(trial_id=trial["trial"]).key) == body["key"]


def hold_lock(seconds):
    """Lock the database for ``seconds`` from another connection, as a long admin write would."""
    if connection.vendor == "sqlite":
        other = sqlite3.connect(connection.settings_dict["NAME"], timeout=0, check_same_thread=False)
        other.execute("BEGIN EXCLUSIVE")
    else:
        import psycopg

        s = connection.settings_dict
        other = psycopg.connect(host=s["HOST"] or "127.0.0.1", port=s["PORT"] or 5432, user=s["USER"], dbname=s["NAME"])
        other.execute("LOCK TABLE studies_response IN ACCESS EXCLUSIVE MODE")
    release = threading.Timer(seconds, lambda: (other.rollback(), other.close()))
    release.start()
    return release


def test_briefly_locked_database_delays_the_answer_but_keeps_it(study):
    with running(server_env()) as server:
        driver, csrf, trial = first_trial(server, study, "lock-1")
        release = hold_lock(1.5)
        started = time.monotonic()
        reply = driver.session.post(server.url + trial["answer_url"], json=answer_body(),
                                    headers={"X-CSRFToken": csrf, "Referer": server.url + "/"}, timeout=30)
        waited = time.monotonic() - started
        release.join()
    assert reply.status_code == 201, reply.text
    assert waited >= 1.0  # it waited for the lock rather than failing
    assert Response.objects.filter(trial_id=trial["trial"]).count() == 1


def test_database_locked_past_the_timeout_answers_503_then_the_retry_is_stored_once(study):
    if connection.vendor != "sqlite":
        pytest.skip("PostgreSQL waits for locks; SQLite's busy timeout is what runs out")
    with running(server_env(SQLITE_BUSY_TIMEOUT="0.3")) as server:
        driver, csrf, trial = first_trial(server, study, "lock-2")
        body, headers = answer_body(), {"X-CSRFToken": csrf, "Referer": server.url + "/"}
        url = server.url + trial["answer_url"]
        release = hold_lock(2.0)
        busy = driver.session.post(url, json=body, headers=headers, timeout=30)
        release.join()
        retried = driver.session.post(url, json=body, headers=headers, timeout=30)
    assert busy.status_code == 503
    assert busy.headers["Retry-After"] == "2"
    assert "Nothing you answered is lost" in busy.json()["error"]
    assert "Traceback" not in busy.text
    assert retried.status_code == 201, retried.text
    assert Response.objects.filter(trial_id=trial["trial"]).count() == 1
