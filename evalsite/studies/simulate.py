"""Simulated raters that go through the real rater pages and answer endpoint, for dry runs and tests.

A driver speaks HTTP (``requests`` against a running server) or calls the site in-process (Django's
test client); either way every page and answer goes through the same views, CSRF checks included.
The simulator reads stimulus conditions from the database, never from the pages (they carry none).
"""
import json
import re
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from html import unescape

import numpy as np

# Illustrative defaults shaped like the paper's Fig. 8 (Original 3.4, No Head 2.32, jDBN-3 close to
# Original, Separate and Only Head lower) and Fig. 9 (jDBN-3 preferred to Separate 57.6% of the
# time; Original preferred to both). Only 3.4, 2.32 and 0.576 are from the paper's text.
FIG8_MEANS = {
    "original": 3.40, "no_eyebrow": 3.38, "no_head": 2.32, "separate": 2.95,
    "only_head": 2.93, "jdbn1": 3.05, "jdbn2": 3.15, "jdbn3": 3.30,
}
FIG9_PREFERENCES = {"jdbn3-separate": 0.576, "original-separate": 0.70, "original-jdbn3": 0.62}

CSRF_INPUT = re.compile(r'name="csrfmiddlewaretoken" value="([^"]+)"')
TRIAL_DATA = re.compile(r'<script type="application/json" id="trial-data">(.*?)</script>', re.S)
VIDEO_ID = re.compile(r'<(?:video|audio) class="stimulus" src="[^"]*/m/([A-Za-z0-9_-]+)"')
INSTRUCTION = re.compile(r'id="instruction">(.*?)</p>', re.S)
# Category pages (ACR, CMOS): each button's score and label; MUSHRA pages: each slider's stimulus.
CATEGORY = re.compile(r'data-score="(-?\d+)"[^>]*>(?:<span[^>]*>[^<]*</span>)?\s*([^<]+?)\s*</button>')
MUSHRA_SLIDER = re.compile(r'class="mushra-score[^"]*"[^>]*data-stimulus="([A-Za-z0-9_-]+)"')
ACTION = re.compile(r'<form method="post" action="([^"]+)"')
SLIDER = re.compile(r'<input type="range" id="score"[^>]*? min="([^"]+)" max="([^"]+)" step="([^"]+)"')
QUESTIONNAIRE = re.compile(r'<form method="post" action="[^"]+" class="questionnaire".*?</form>', re.S)
FORM_FIELD = re.compile(r'<(input|textarea|select)\b([^>]*)>')
FIELD_ATTR = re.compile(r'([a-zA-Z_-]+)="([^"]*)"')
SCALE_ENDS = re.compile(r'<div class="scale"><span>(.*?)</span><span>(.*?)</span></div>', re.S)


@dataclass
class EffectModel:
    means: dict = field(default_factory=lambda: dict(FIG8_MEANS))
    preferences: dict = field(default_factory=lambda: dict(FIG9_PREFERENCES))
    rater_sd: float = 0.4  # per-rater offset of the whole scale
    noise_sd: float = 0.7  # per-trial noise
    no_preference: float = 0.0  # chance of "no preference" where the study offers it
    lapse: float = 0.0  # chance of ignoring an instructed attention check
    playback_failure: float = 0.0  # chance of pressing "video does not play"

    def score(self, condition, bias, rng):
        # A condition the model has no mean for (a study's own) sits in the middle of the scale.
        mean = self.means.get(condition, 2.5)
        return float(np.clip(round(mean + bias + rng.normal(0, self.noise_sd), 2), 0, 5))

    def prefers_first(self, a, b, rng):
        """Whether a rater shown conditions a and b picks a."""
        if f"{a}-{b}" in self.preferences:
            return rng.random() < self.preferences[f"{a}-{b}"]
        if f"{b}-{a}" in self.preferences:
            return rng.random() >= self.preferences[f"{b}-{a}"]
        return rng.random() < 0.5


def parse_pairs(text, cast=float):
    """"a=1,b=2" -> {"a": 1.0, "b": 2.0}; names the bad item on error."""
    out = {}
    for item in filter(None, (part.strip() for part in (text or "").split(","))):
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"expected NAME=VALUE, got {item!r}")
        out[name.strip()] = cast(value)
    return out


class ClientDriver:
    """In-process: Django's test client with CSRF enforced, as a browser would meet it."""

    def __init__(self):
        from django.test import Client

        self.client = Client(enforce_csrf_checks=True)

    def get(self, path):
        r = self.client.get(path, follow=True)
        return r.status_code, r.content.decode()

    def post_form(self, path, data):
        r = self.client.post(path, data, follow=True)
        return r.status_code, r.content.decode()

    def post_json(self, path, body, csrf):
        r = self.client.post(path, body, content_type="application/json", headers={"X-CSRFToken": csrf})
        return r.status_code, r.content.decode()


class HttpDriver:
    """Over the network with ``requests``, against a running server at ``base_url``."""

    def __init__(self, base_url, timeout=30):
        import requests

        self.base, self.timeout = base_url.rstrip("/"), timeout
        self.session = requests.Session()

    def _headers(self):
        return {"Referer": self.base + "/"}

    def get(self, path):
        r = self.session.get(self.base + path, timeout=self.timeout)
        return r.status_code, r.text

    def post_form(self, path, data):
        r = self.session.post(self.base + path, data=data, headers=self._headers(), timeout=self.timeout)
        return r.status_code, r.text

    def post_json(self, path, body, csrf, attempts=5):
        """Send an answer; on a dropped connection send the same body (same idempotency key) again, as
        the trial page's script does, so the server stores it once."""
        import requests

        headers = {**self._headers(), "X-CSRFToken": csrf}
        for attempt in range(attempts):
            try:
                r = self.session.post(self.base + path, json=body, headers=headers, timeout=self.timeout)
                return r.status_code, r.text
            except requests.ConnectionError:
                if attempt == attempts - 1:
                    raise
                time.sleep(0.2 * 2 ** attempt)


@dataclass
class RaterRun:
    external_id: str
    state: str = "started"
    answers: list = field(default_factory=list)  # (trial id, idempotency key) of every stored answer
    errors: list = field(default_factory=list)


def _answer(page, effect, bias, rng, conditions, allow_none):
    """The JSON body a rater with this effect model sends for the trial on ``page``."""
    ids = VIDEO_ID.findall(page)
    instruction = unescape(INSTRUCTION.search(page).group(1)) if INSTRUCTION.search(page) else ""
    response_time = int(rng.gamma(4, 600))
    body = {"key": str(uuid.uuid4()), "played_to_end": True, "response_time_ms": response_time,
            "page_time_ms": response_time + 1500 * len(ids),
            "log": [{"t": 0, "type": "play"}, {"t": 1000, "type": "ended"}]}
    if rng.random() < effect.playback_failure:
        return {**body, "playback_failed": True, "played_to_end": False}
    lapse = rng.random() < effect.lapse
    sliders = MUSHRA_SLIDER.findall(page)
    if sliders:  # MUSHRA: the 0-5 model scaled to 0-100 for every rated stimulus
        body["scores"] = [{"stimulus": sid, "score": round(20 * effect.score(conditions[sid], bias, rng)),
                           "played": True} for sid in sliders]
        return body
    categories = [(int(value), unescape(label)) for value, label in CATEGORY.findall(page)]
    if categories:
        wanted = re.search(r"<b>(.*?)</b>", instruction)
        targets = [v for v, label in categories if wanted and unescape(wanted.group(1)) == label]
        if targets and not lapse:
            body["score"] = targets[0]
        elif len(ids) == 1:  # ACR: the 0-5 model on the five categories 1..5
            body["score"] = 1 + int(round(effect.score(conditions[ids[0]], bias, rng) * 4 / 5))
        elif rng.random() < effect.no_preference:  # CMOS: 0 is "About the same"
            body["score"] = 0
        else:  # CMOS: the preferred side, by 1 to 3
            first = effect.prefers_first(conditions[ids[0]], conditions[ids[1]], rng)
            body["score"] = (-1 if first else 1) * int(rng.integers(1, 4))
        return body
    if len(ids) == 1:
        # The study's slider: the 0..5 model mapped onto its range and step (the paper's is 0..5).
        low, high, step = (float(v) for v in SLIDER.search(page).groups())
        if instruction and not lapse:
            ends = SCALE_ENDS.search(page)
            wanted = re.search(r"<b>(.*?)</b>", instruction)
            at_high = ends and wanted and unescape(wanted.group(1)) == unescape(ends.group(2))
            body["score"] = high if at_high else low
        else:
            x = effect.score(conditions[ids[0]], bias, rng)
            body["score"] = round(low + round((high - low) * x / 5 / step) * step, 10)
        return body
    if instruction and not lapse:
        body["side"] = "left" if "<b>A</b>" in instruction else "right"
    elif allow_none and rng.random() < effect.no_preference:
        body["side"] = "none"
    else:
        first = effect.prefers_first(conditions[ids[0]], conditions[ids[1]], rng)
        body["side"] = "left" if first else "right"
    return body


def questionnaire_answers(page, rng):
    """Answers for every item of a questionnaire page, as a rater would fill it in: one option of each
    single-choice and Likert item, one or two of a multiple-choice item, a number within the item's
    bounds, a short text. Drawn from ``rng``; the screening items may end the rater's part, as for people."""
    form = QUESTIONNAIRE.search(page)
    if form is None:
        return None
    choices, data = {}, {}
    for tag, attributes in FORM_FIELD.findall(form.group(0)):
        attr = dict(FIELD_ATTR.findall(attributes))
        name, kind = attr.get("name"), attr.get("type", "text" if tag == "input" else tag)
        if not name or name == "csrfmiddlewaretoken":
            continue
        if kind in ("radio", "checkbox"):
            choices.setdefault(name, (kind, []))[1].append(unescape(attr.get("value", "")))
        elif kind == "number":
            low = float(attr.get("min", 0))
            high = float(attr.get("max", low + 60))
            value = low + (high - low) * rng.random()
            data[name] = str(int(round(value))) if attr.get("inputmode") == "numeric" else f"{value:.1f}"
        else:
            data[name] = "simulated answer"
    for name, (kind, values) in choices.items():
        if kind == "radio":
            data[name] = values[int(rng.integers(len(values)))]
        else:
            picked = rng.choice(len(values), size=min(len(values), int(rng.integers(1, 3))), replace=False)
            data[name] = [values[int(i)] for i in sorted(picked)]
    return data


def run_rater(driver, entry_path, external_id, effect, rng, conditions, max_steps=2000):
    """Take one rater from the study link to the end (or to a break they must wait out)."""
    run = RaterRun(external_id)
    bias = rng.normal(0, effect.rater_sd)
    status, page = driver.get(f"{entry_path}?PROLIFIC_PID={external_id}&STUDY_ID=sim&SESSION_ID={external_id}")
    for _ in range(max_steps):
        if status >= 400:
            run.state = "refused"
            run.errors.append((status, page[:200]))
            return run
        csrf = CSRF_INPUT.search(page)
        if 'id="completion-code"' in page or "The study has ended" in page:
            run.state = "done" if 'id="completion-code"' in page else "ended"
            return run
        if 'id="wait"' in page:
            run.state = "on_break"
            return run
        data = TRIAL_DATA.search(page)
        if data:
            client = json.loads(data.group(1))
            body = _answer(page, effect, bias, rng, conditions, 'id="choose-none"' in page)
            code, reply = driver.post_json(client["answer_url"], body, csrf.group(1))
            if code in (200, 201):
                run.answers.append((client["trial"], body["key"]))
            else:
                run.errors.append((code, reply[:200]))
            status, page = driver.get(client["home_url"])
            continue
        action = ACTION.search(page)
        if action is None:
            run.state = "stuck"
            return run
        form = questionnaire_answers(page, rng) or {"agree": "yes"}
        status, page = driver.post_form(unescape(action.group(1)), {"csrfmiddlewaretoken": csrf.group(1), **form})
    run.state = "stuck"
    return run


class StimulusConditions(dict):
    """{id a page links: condition} for a study's stimulus set, what a simulated rater "perceives". The ids
    of a repeated trial's aliases (made when a rater is admitted) are looked up when first met."""

    def __init__(self, study):
        from stimuli.models import Stimulus

        super().__init__(Stimulus.objects.filter(stimulus_set=study.stimulus_set).values_list("id", "condition"))

    def __missing__(self, url_id):
        from stimuli.models import StimulusAlias

        condition = StimulusAlias.objects.filter(pk=url_id).values_list("stimulus__condition", flat=True).first()
        if condition is None:
            raise KeyError(url_id)
        self[url_id] = condition
        return condition


def simulate(study, raters, effect=None, seed=0, base_url=None, workers=1, first=0):
    """Run ``raters`` simulated raters (ids sim-<seed>-<i>) through ``study``; returns their RaterRuns."""
    from django.urls import reverse

    effect = effect or EffectModel()
    conditions = StimulusConditions(study)
    entry = reverse("study_entry", args=[study.code])

    def one(i):
        driver = HttpDriver(base_url) if base_url else ClientDriver()
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), i]))
        return run_rater(driver, entry, f"sim-{seed}-{i}", effect, rng, conditions)

    indices = range(first, first + raters)
    if workers <= 1:
        return [one(i) for i in indices]
    with ThreadPoolExecutor(workers) as pool:
        return list(pool.map(one, indices))
