"""docs/own-study.md works exactly as printed: its code blocks are extracted and run in order.

Shell blocks run in bash (media generation) or, for ``.venv/bin/python manage.py ...`` lines, as the same
management command with the same arguments; a block whose info string names a file (```csv
my-study/manifest.csv) is written to that file. Between loading and exporting, three raters take
the study through the rater pages with known answers, and the export and report are checked.
"""
import json
import re
import shlex
import subprocess
from pathlib import Path

import pandas as pd
from django.core.management import call_command
from django.urls import reverse

from evalsite.studies.models import DONE, Study

from .factories import answer, enter, to_trials

DOC = Path(__file__).resolve().parents[2] / "docs" / "own-study.md"
FENCE = re.compile(r"^```(\w+)(?: (\S+))?\n(.*?)^```$", re.M | re.S)
# Each rater's score per condition (before the per-rater offset): known answers for the report.
SCORES = {"f3": 4, "m3": 3, "slow": 1}


def blocks():
    return [(lang, path, body) for lang, path, body in FENCE.findall(DOC.read_text())]


def run_block(body, capsys):
    lines = [line for line in body.splitlines() if line.strip()]
    if all(line.startswith(".venv/bin/python manage.py ") for line in lines):
        for line in lines:
            call_command(*shlex.split(line)[2:])
        return capsys.readouterr().out
    subprocess.run(["bash", "-e", "-c", body], check=True)
    return ""


def take_study(client, study, pid, offset):
    """A rater who rates each condition at its SCORES value plus ``offset`` and follows every check."""
    _, rater = enter(client, study, pid)
    to_trials(client, rater)
    given = {}
    for trial in rater.trials.select_related("stimulus").order_by("index"):
        if trial.attention_check == "instructed":
            score = trial.instructed_score
        elif trial.attention_check == "repeat":
            score = given[trial.repeat_of_id]
        else:
            score = min(5, max(1, SCORES[trial.stimulus.condition] + offset))
        given[trial.pk] = score
        rater.refresh_from_db()
        if rater.state == "break":
            client.post(reverse("rater_continue", args=[rater.token]))
        response = answer(client, trial, score=score, response_time_ms=4000, page_time_ms=6000)
        assert response.status_code == 201, response.content
    rater.refresh_from_db()
    return rater


def test_the_documented_example_runs_as_printed(client, db, settings, tmp_path, monkeypatch, capsys):
    settings.STIMULI_ROOT = tmp_path / "served"
    monkeypatch.chdir(tmp_path)
    found = blocks()
    assert [lang for lang, _, _ in found] == ["sh", "csv", "yaml", "sh", "sh"]
    outputs = []
    for lang, path, body in found[:4]:  # media, manifest, study file, import + load
        if path:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            Path(path).write_text(body)
        else:
            outputs.append(run_block(body, capsys))
    study = Study.objects.get(slug="voices-naturalness")
    assert f"/s/{study.code}/?PROLIFIC_PID=<id>" in outputs[-1]
    assert study.stimulus_set.stimuli.count() == 12 and study.completion_code == "VOICES-2027"

    raters = [take_study(client, study, f"rater{i}", offset) for i, offset in enumerate((0, 1, -1))]
    assert {r.state for r in raters} == {DONE}
    trials = raters[0].trials
    # As the page says: 12 stimuli in two sessions of 6, a practice trial, a check per session, a repeat.
    assert (trials.count(), trials.filter(session=0).count()) == (16, 1)
    assert trials.filter(session=1).count() == 7 and trials.filter(session=2).count() == 8

    run_block(found[4][2], capsys)  # export and report
    frame = pd.read_csv("my-study/ratings.csv")
    analysed = frame[frame.attention_check.isna()]
    assert len(analysed) == 3 * 12 and set(analysed["item"]) == {"s1", "s2", "s3", "s4"}
    means = analysed.groupby("condition").score.mean().to_dict()
    assert means == {"f3": 4.0, "m3": 3.0, "slow": (1 + 2 + 1) / 3}
    design = json.loads(Path("my-study/design.json").read_text())
    assert [c["display"] for c in design["conditions"]] == ["Voice F3", "Voice M3", "Slow default voice"]
    assert set(frame.design_hash) == {design["design_hash"]}
    report = Path("my-study/report")
    assert (report / "report.html").exists() and (report / "results.json").exists()
    assert "Voice F3" in (report / "report.html").read_text()
