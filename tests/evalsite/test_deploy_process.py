"""deploy.process: stopping the servers' process groups (stop_groups) and the granian server it runs."""
import signal
import subprocess
import sys

from deploy.process import Server, stop_groups

# Loses its first SIGTERM, as a granian worker does while it imports the app, and exits 0 on the next one.
LOSES_FIRST_SIGTERM = """
import signal, sys, time
seen = []
def on_term(*_):
    seen.append(1)
    if len(seen) > 1:
        sys.exit(0)
signal.signal(signal.SIGTERM, on_term)
print("ready", flush=True)
while True:
    time.sleep(0.01)
"""

IGNORES_SIGTERM = """
import signal, time
signal.signal(signal.SIGTERM, signal.SIG_IGN)
print("ready", flush=True)
while True:
    time.sleep(0.01)
"""


def started(source):
    proc = subprocess.Popen([sys.executable, "-c", source], stdout=subprocess.PIPE, text=True, start_new_session=True)
    assert proc.stdout.readline().strip() == "ready"
    return proc


def test_a_lost_sigterm_is_sent_again_and_the_process_ends_by_its_own_handler():
    proc = started(LOSES_FIRST_SIGTERM)
    stop_groups([proc], timeout=30, resend_every=0.2)
    assert proc.returncode == 0   # not -SIGKILL: the second SIGTERM reached it


def test_a_process_that_ignores_sigterm_is_killed_after_the_timeout():
    proc = started(IGNORES_SIGTERM)
    stop_groups([proc], timeout=0.5, resend_every=0.1)
    assert proc.returncode == -signal.SIGKILL


def test_several_groups_are_stopped_and_one_already_ended_is_left_alone():
    ended = subprocess.Popen([sys.executable, "-c", "pass"], start_new_session=True)
    ended.wait()
    procs = [started(LOSES_FIRST_SIGTERM), started(LOSES_FIRST_SIGTERM), ended]
    stop_groups(procs, timeout=30, resend_every=0.2)
    assert [p.returncode for p in procs] == [0, 0, 0]


def test_granian_stopped_as_soon_as_it_answers_exits_without_being_killed(tmp_path):
    # The first worker answers while the second may still import the app: the race stop_groups covers.
    for _ in range(3):
        server = Server({"DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}",
                         "VPL_ALLOW_INSECURE_KEY": "1", "DEBUG": "0"}, workers=2).start()
        server.stop()
        assert server.proc.returncode != -signal.SIGKILL
