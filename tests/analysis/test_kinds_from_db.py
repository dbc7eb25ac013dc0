"""Reports of MUSHRA and CMOS studies taken through the rater endpoints: the kind's section, its screening,
the study's condition names and its design hash."""
import json
import uuid

import pytest
from django.core.management import call_command
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.studyfile import study_design_hash
from tests.studies.factories import MUSHRA_CONDITIONS, answer, enter, make_item_set, make_study, to_trials


def take_mushra(client, study, participant, by_condition):
    from stimuli.models import Stimulus

    _, rater = enter(client, study, participant)
    rater = to_trials(client, rater)
    while (trial := next_trial(rater)) is not None:
        condition = dict(Stimulus.objects.filter(pk__in=trial.stimuli).values_list("id", "condition"))
        scores = [{"stimulus": s, "score": by_condition[condition[s]], "played": True} for s in trial.stimuli]
        body = {"key": str(uuid.uuid4()), "played_to_end": True, "response_time_ms": 4000, "scores": scores}
        assert client.post(reverse("rater_answer", args=[rater.token, trial.pk]), body,
                           content_type="application/json").status_code == 201
        rater.refresh_from_db()


def test_mushra_study_report(db, client, tmp_path):
    study = make_study(make_item_set(), kind="mushra", slug="mushra-report", conditions=MUSHRA_CONDITIONS,
                       practice=0, sessions=1)
    take_mushra(client, study, "good", {"c_hid": 96, "c_anc": 15, "c_sysa": 70, "c_sysb": 45})
    take_mushra(client, study, "lax", {"c_hid": 70, "c_anc": 30, "c_sysa": 72, "c_sysb": 60})  # ref < 90 everywhere
    take_mushra(client, study, "fine", {"c_hid": 100, "c_anc": 10, "c_sysa": 64, "c_sysb": 41})
    out = tmp_path / "r"
    call_command("analyze", "--study", study.slug, "--out", str(out), "--bootstrap", "20")
    results = json.loads((out / "results.json").read_text())
    assert results["meta"]["design_hash"] == study_design_hash(study) and results["meta"]["kind"] == "mushra"
    assert results["screening"]["excluded_raters"] == ["r001"]  # the BS.1534 post-screening
    means = {row["condition"]: row["mean"] for row in results["screened"]["mushra"]["means"]}
    assert means == pytest.approx({"c_hid": 98, "c_anc": 12.5, "c_sysa": 67, "c_sysb": 43})
    everyone = {row["condition"]: row["mean"] for row in results["all_raters"]["mushra"]["means"]}
    assert everyone["c_hid"] == pytest.approx((96 + 70 + 100) / 3)
    text = (out / "report.html").read_text()
    assert 'id="section-mushra"' in text and "Hidden reference" in text and "System A" in text


def test_cmos_study_report(db, client, tmp_path):
    from tests.studies.factories import make_stimulus_set

    study = make_study(make_stimulus_set("cmos-set", speakers=1, sentences=2), kind="cmos", slug="cmos-report",
                       sessions=1, practice=0, instructed_per_session=0, repeats=0,
                       pairs=[["separate", "jdbn3"]])
    _, rater = enter(client, study, "c1")
    rater = to_trials(client, rater)
    from stimuli.models import Stimulus

    while (trial := next_trial(rater)) is not None:
        left = Stimulus.objects.get(pk=trial.left_id).condition
        # jDBN-3 one step better wherever it is shown, on either side
        assert answer(client, trial, score=1 if left == "separate" else -1).status_code == 201
        rater.refresh_from_db()
    out = tmp_path / "c"
    call_command("analyze", "--study", study.slug, "--out", str(out), "--bootstrap", "20")
    results = json.loads((out / "results.json").read_text())
    row = results["all_raters"]["cmos"]["pairs"][0]
    assert (row["a"], row["b"], row["cmos"], row["n_b_better"]) == ("separate", "jdbn3", 1.0, row["n"])
    assert "CMOS jDBN-3 relative to Separate: +1.00" in (out / "report.html").read_text()


def test_the_study_files_bs1534_thresholds_reach_the_screening(db, client, tmp_path):
    study = make_study(make_item_set(), kind="mushra", slug="mushra-strict", conditions=MUSHRA_CONDITIONS,
                       practice=0, sessions=1, screening={"hidden_reference_min": 97, "max_fraction_below": 0.15})
    take_mushra(client, study, "good", {"c_hid": 96, "c_anc": 15, "c_sysa": 70, "c_sysb": 45})  # 96 < 97
    take_mushra(client, study, "fine", {"c_hid": 100, "c_anc": 10, "c_sysa": 64, "c_sysb": 41})
    out = tmp_path / "s"
    call_command("analyze", "--study", study.slug, "--out", str(out), "--bootstrap", "20")
    results = json.loads((out / "results.json").read_text())
    assert results["screening"]["excluded_raters"] == ["r000"]
    assert results["screening"]["mushra_rules"] == {"reference_below": 97.0, "max_share": 0.15,
                                                    "mid_anchor_above": 90.0}
    assert results["screening"]["checks_available"]["BS.1534 mid-range anchor"] is False   # no mid_anchor here


def test_a_mid_range_anchor_scored_above_its_threshold_excludes_the_rater(db, client, tmp_path):
    """BS.1534-3's second post-screening rule, with the study file's threshold (mid_anchor_max)."""
    conditions = [dict(c, role="mid_anchor") if c["name"] == "c_anc" else c for c in MUSHRA_CONDITIONS]
    study = make_study(make_item_set(), kind="mushra", slug="mushra-mid", conditions=conditions, practice=0,
                       sessions=1, screening={"mid_anchor_max": 80})
    take_mushra(client, study, "sharp", {"c_hid": 100, "c_anc": 80, "c_sysa": 70, "c_sysb": 45})  # 80 is not above
    take_mushra(client, study, "blunt", {"c_hid": 100, "c_anc": 85, "c_sysa": 72, "c_sysb": 60})
    out = tmp_path / "m"
    call_command("analyze", "--study", study.slug, "--out", str(out), "--bootstrap", "20")
    results = json.loads((out / "results.json").read_text())
    assert results["screening"]["excluded_raters"] == ["r001"] and results["meta"]["primary"] == "screened"
    assert results["screening"]["mushra_rules"]["mid_anchor_above"] == 80.0
    assert results["screening"]["checks_available"]["BS.1534 mid-range anchor"] is True
    row = {r["rater"]: r for r in results["screening_table"]}["r001"]
    assert row["mid_anchor_above"] == row["mid_anchor_items"] > 0 and row["share_above"] == 1.0


def test_acr_study_report_gives_mos_with_t_intervals(db, client, tmp_path):
    import numpy as np
    from scipy import stats

    from stimuli.models import Stimulus
    from tests.studies.factories import make_stimulus_set

    study = make_study(make_stimulus_set("acr-set", speakers=1, sentences=2), kind="acr", slug="acr-report",
                       sessions=1, practice=0, instructed_per_session=0, repeats=0)
    given = {}
    for participant in ("a1", "a2", "a3"):
        _, rater = enter(client, study, participant)
        rater = to_trials(client, rater)
        while (trial := next_trial(rater)) is not None:
            condition = Stimulus.objects.get(pk=trial.stimulus_id).condition
            score = 1 + (len(condition) + rater.index + trial.index) % 5  # categories 1..5
            assert answer(client, trial, score=score).status_code == 201
            given.setdefault(condition, []).append(score)
            rater.refresh_from_db()
    out = tmp_path / "a"
    call_command("analyze", "--study", study.slug, "--out", str(out), "--bootstrap", "20")
    results = json.loads((out / "results.json").read_text())
    assert results["meta"]["kind"] == "acr" and results["meta"]["score_range"] == [1.0, 5.0]
    row = next(r for r in results["all_raters"]["ratings"]["summary"] if r["condition"] == "jdbn3")
    scores = np.array(given["jdbn3"], dtype=float)
    half = stats.t.ppf(0.975, len(scores) - 1) * scores.std(ddof=1) / np.sqrt(len(scores))
    assert (row["mean"], row["ci_low"], row["ci_high"]) == pytest.approx(
        (scores.mean(), scores.mean() - half, scores.mean() + half), rel=1e-12)
    assert "MOS per condition with 95% CI (t interval" in (out / "report.html").read_text()
    assert "anova" in results["all_raters"]["ratings"] and "mixed_model" in results["all_raters"]["ratings"]


def test_questionnaire_answers_are_summarised_in_the_report(db, client, tmp_path):
    from evalsite.studies.models import DONE, TRIALS
    from tests.studies.factories import make_stimulus_set

    questions = {"pre": [{"id": "age", "type": "single", "text": "Age band", "options": ["18-29", "30-49"]},
                         {"id": "device", "type": "multiple", "text": "Device", "options": ["headphones", "laptop"]}],
                 "post": [{"id": "hours", "type": "number", "text": "Hours", "min": 0, "max": 24}]}
    study = make_study(make_stimulus_set("q-set", speakers=1, sentences=1), slug="q-report", questionnaires=questions,
                       stimuli_per_rater=4, practice=0, instructed_per_session=0, repeats=0, sessions=1)
    given = [("18-29", "headphones;laptop", 2.0), ("30-49", "laptop", 4.0), ("18-29", "laptop", 3.0)]
    for i, (age, device, hours) in enumerate(given):
        _, rater = enter(client, study, f"q{i}")
        client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
        questionnaire = reverse("rater_questionnaire", args=[rater.token])
        assert client.post(questionnaire, {"age": age, "device": device.split(";")}).status_code == 302
        client.post(reverse("rater_start", args=[rater.token]))
        rater.refresh_from_db()
        while (trial := next_trial(rater)) is not None and rater.state == TRIALS:
            assert answer(client, trial, score=1.0 + i).status_code == 201
            rater.refresh_from_db()
        assert client.post(questionnaire, {"hours": f"{hours:g}"}).status_code == 302
        rater.refresh_from_db()
        assert rater.state == DONE
    out = tmp_path / "q"
    call_command("analyze", "--study", study.slug, "--out", str(out), "--bootstrap", "20")
    results = json.loads((out / "results.json").read_text())
    counts = {(a["question"], a["answer"]): a["n"] for a in results["questionnaire"]["answers"]}
    assert counts == {("age", "18-29"): 2, ("age", "30-49"): 1, ("device", "headphones"): 1, ("device", "laptop"): 3}
    hours = next(q for q in results["questionnaire"]["questions"] if q["question"] == "hours")
    assert (hours["n_answered"], hours["mean"], hours["median"]) == (3, 3.0, 3.0)
    assert 'id="section-questionnaire"' in (out / "report.html").read_text()
