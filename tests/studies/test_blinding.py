"""Nothing a rater can see names a condition: every page, answer reply, script, style and media header."""
import re

import numpy as np
from django.contrib.staticfiles import finders

from evalsite.studies.models import Response
from evalsite.studies.simulate import ClientDriver, EffectModel, StimulusConditions, run_rater
from stimuli.models import CONDITIONS

from .factories import make_study

# Condition codes and labels, and the stimulus attributes that would give a condition away.
FORBIDDEN = sorted({code for code, _ in CONDITIONS} | {label for _, label in CONDITIONS}
                   | {code.replace("_", " ") for code, _ in CONDITIONS} | {"jdbn", "mismatch", "training"})
PATTERN = re.compile("|".join(re.escape(word) for word in FORBIDDEN), re.I)


class RecordingDriver(ClientDriver):
    """The in-process client, keeping every body and header a rater's browser would receive."""

    def __init__(self):
        super().__init__()
        self.seen = []

    def _keep(self, result):
        self.seen.append(result[1])
        return result

    def get(self, path):
        return self._keep(super().get(path))

    def post_form(self, path, data):
        return self._keep(super().post_form(path, data))

    def post_json(self, path, body, csrf):
        return self._keep(super().post_json(path, body, csrf))


def leaks(text):
    return sorted(set(m.group(0).lower() for m in PATTERN.finditer(text)))


def test_the_forbidden_words_are_found_where_they_occur():
    assert leaks("a jDBN-3 clip, No Head, no_eyebrow, the Original") == ["jdbn-3", "no head", "no_eyebrow", "original"]


def run_study(study, pid):
    driver = RecordingDriver()
    conditions = StimulusConditions(study)
    effect = EffectModel(lapse=0.5, playback_failure=0.1)
    run = run_rater(driver, f"/s/{study.code}/", pid, effect, np.random.default_rng(0), conditions)
    return run, driver.seen


def test_no_condition_name_in_any_rater_visible_response(media_set, client):
    for kind in ("rating", "preference"):
        options = {"stimuli_per_rater": 6} if kind == "rating" else {"allow_no_preference": True}
        study = make_study(media_set, kind=kind, slug=f"blind-{kind}", **options)
        run, seen = run_study(study, f"blind{kind}")
        assert run.state == "done" and run.errors == []
        assert Response.objects.filter(trial__rater__study=study).count() == len(run.answers)
        pages = [text for text in seen if "<html" in text]
        assert any('id="trial-data"' in p for p in pages) and any("completion-code" in p for p in pages)
        for text in seen:
            assert leaks(text) == [], text[:300]
        # The media the pages point to: headers carry no file name or condition either.
        for sid in re.findall(r'/m/([A-Za-z0-9_-]+)"', "".join(pages))[:4]:
            media = client.get(f"/m/{sid}", headers={"range": "bytes=0-99"})
            assert media.status_code == 206
            assert leaks(str(dict(media.headers))) == []
    for asset in ("studies/trial.js", "studies/answer.js", "studies/mushra.js", "studies/studies.css"):
        with open(finders.find(asset), encoding="utf-8") as f:
            assert leaks(f.read()) == []
    refusal = client.get(f"/s/{study.code}/")  # an incomplete link
    assert refusal.status_code == 400 and leaks(refusal.content.decode()) == []


def test_a_repeated_check_links_its_media_under_ids_and_etags_of_its_own(media_set, client):
    # The red-team sweep matched a repeat to its first showing by URL and ETag (the browser even served
    # it from cache), and copied the earlier answer.
    from django.urls import reverse

    from evalsite.studies.models import BREAK, DONE, Rater, Trial
    from evalsite.studies.simulate import VIDEO_ID

    from .factories import answer, enter, to_trials

    for kind in ("rating", "preference"):
        study = make_study(media_set, kind=kind, slug=f"repeat-{kind}", practice=0, instructed_per_session=0,
                           repeats=1, sessions=2)
        _, rater = enter(client, study, f"rep{kind}")
        rater = to_trials(client, rater)
        linked = {}
        while rater.state != DONE:
            page = client.get(reverse("rater_home", args=[rater.token])).content.decode()
            if rater.state == BREAK:
                client.post(reverse("rater_continue", args=[rater.token]))
            else:
                trial = rater.trials.filter(response__isnull=True).order_by("index").first()
                linked[trial.pk] = VIDEO_ID.findall(page)
                assert answer(client, trial).status_code == 201
            rater = Rater.objects.get(pk=rater.pk)
        repeat = Trial.objects.get(rater=rater, attention_check="repeat")
        first, again = linked[repeat.repeat_of_id], linked[repeat.pk]
        shown = {sid for ids in linked.values() for sid in ids if sid not in again}
        assert len(again) == len(first) >= 1 and not set(again) & shown, kind
        for url_id in again:   # an alias: the same bytes and headers as the stimulus, its own ETag
            stimulus = repeat.media_aliases and next(s for s, a in repeat.media_aliases.items() if a == url_id)
            original, alias = (client.get(f"/m/{i}", headers={"range": "bytes=0-"}) for i in (stimulus, url_id))
            assert alias.status_code == original.status_code == 206
            assert b"".join(alias.streaming_content) == b"".join(original.streaming_content)
            a, o = dict(alias.headers), dict(original.headers)
            assert a.pop("ETag") != o.pop("ETag") and a == o
            assert re.fullmatch(r'"[0-9a-f]{64}"', alias["ETag"])
    assert client.get("/m/AAAAAAAAAAAAAAAAAAAAAA").status_code == 404
