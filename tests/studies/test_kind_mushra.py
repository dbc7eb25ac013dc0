"""The MUSHRA kind (evalsite/studies/kinds/mushra.py): options, seeded pages, answers, export, post-screening."""
import uuid

import pytest
from django.core.exceptions import ValidationError
from django.urls import reverse

from evalsite.studies.assignment import next_trial
from evalsite.studies.export import SOURCE_COLUMNS, study_design, study_frame
from evalsite.studies.kinds import get_kind
from evalsite.studies.models import DONE, Trial

from .factories import MUSHRA_CONDITIONS, enter, make_item_set, make_study, to_trials

KIND = get_kind("mushra")
ROLE = {c["name"]: c.get("role", "") for c in MUSHRA_CONDITIONS}


@pytest.fixture
def item_set(db):
    return make_item_set()


def mushra_study(item_set, **config):
    options = dict(conditions=MUSHRA_CONDITIONS, practice=0, sessions=1)
    options.update(config)
    return make_study(item_set, kind="mushra", slug=f"mushra-{uuid.uuid4().hex[:6]}", **options)


def post(client, trial, scores, **extra):
    body = {"key": str(uuid.uuid4()), "played_to_end": True, "response_time_ms": 900, "scores": scores, **extra}
    return client.post(reverse("rater_answer", args=[trial.rater.token, trial.pk]), body,
                       content_type="application/json")


def scores_for(trial, by_condition):
    from stimuli.models import Stimulus

    condition = dict(Stimulus.objects.filter(pk__in=trial.stimuli).values_list("id", "condition"))
    return [{"stimulus": s, "score": by_condition[condition[s]], "played": True} for s in trial.stimuli]


@pytest.mark.parametrize("config, message", [
    ({"conditions": []}, "design.conditions: a MUSHRA study lists its conditions"),
    ({"conditions": [c for c in MUSHRA_CONDITIONS if c.get("role") != "hidden_reference"]},
     "design.conditions: needs exactly one condition with role hidden_reference"),
    ({"conditions": [{**c, "role": ""} if c.get("role") == "reference" else c for c in MUSHRA_CONDITIONS]},
     "design.conditions: needs exactly one condition with role reference"),
    ({"layout": "grid"}, "design.mushra.layout: must be one of switch, side_by_side"),
    ({"screening": {"hidden_reference_min": 120}}, "design.mushra.screening.hidden_reference_min"),
    ({"screening": {"max_fraction": 0.2}}, "design.mushra.screening: must be a mapping with"),
    ({"screening": {"mid_anchor_max": -1}}, "design.mushra.screening.mid_anchor_max"),
    ({"conditions": [dict(c, role="mid_anchor") if c["name"] in ("c_anc", "c_sysa") else c for c in MUSHRA_CONDITIONS]},
     "design.conditions: at most one condition with role mid_anchor"),
    ({"repeats": 1}, "design.attention.repeats: must be 0 for MUSHRA"),
    ({"labels": ["Excellent", "Good"]}, "design.mushra.labels: must be a list of 5 texts"),
])
def test_bad_options_are_refused_naming_the_key(config, message):
    options = {"conditions": MUSHRA_CONDITIONS, **config}
    if not options["conditions"]:
        with pytest.raises(ValueError, match=message):
            KIND.build_trials([{"id": "x", "condition": "c_ref", "item": "i", "speaker": "s", "sentence": "i",
                                "mismatched": False}], options, 1, 0)
        return
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        KIND.full_config(options)


def test_defaults_have_no_instructed_or_repeated_checks_and_bs1534_screening():
    config = KIND.full_config({"conditions": MUSHRA_CONDITIONS})
    assert (config["instructed_per_session"], config["repeats"]) == (0, 0)
    assert config["screening"] == {"hidden_reference_min": 90.0, "max_fraction_below": 0.15}
    assert config["labels"] == ["Excellent", "Good", "Fair", "Poor", "Bad"] and config["layout"] == "switch"


def test_pages_show_every_rated_condition_of_one_item_in_a_seeded_recorded_order(item_set, client):
    study = mushra_study(item_set, practice=1, sessions=2)
    _, rater = enter(client, study, "m1")
    trials = list(Trial.objects.filter(rater=rater).order_by("index"))
    assert [t.session for t in trials] == [0, 1, 1, 2]  # practice, then 3 items in 2 sessions
    from stimuli.models import Stimulus

    info = {s.id: (s.condition, s.sentence) for s in Stimulus.objects.filter(stimulus_set=item_set)}
    orders = []
    for t in trials:
        ref_condition, item = info[t.stimulus_id]
        assert ref_condition == "c_ref"
        assert sorted(info[s][0] for s in t.stimuli) == ["c_anc", "c_hid", "c_sysa", "c_sysb"]
        assert {info[s][1] for s in t.stimuli} == {item}  # one item per page
        orders.append(tuple(info[s][0] for s in t.stimuli))
    assert sorted(info[t.stimulus_id][1] for t in trials[1:]) == ["item0", "item1", "item2"]
    assert len(set(orders)) > 1  # the order changes from page to page
    # The same study seed and arrival index rebuild the same pages; another rater gets other ones.
    stimuli = [{"id": i, "condition": c, "item": s, "speaker": "S1", "sentence": s, "mismatched": False}
               for i, (c, s) in info.items()]
    again = KIND.build_trials(stimuli, study.config, study.seed, 0)
    assert [(t.stimulus, t.stimuli) for t in again] == [(t.stimulus_id, t.stimuli) for t in trials]
    other = KIND.build_trials(stimuli, study.config, study.seed, 1)
    assert [t.stimuli for t in other] != [t.stimuli for t in trials]


def test_answers_need_every_stimulus_played_and_scored_0_to_100(item_set, client):
    study = mushra_study(item_set)
    _, rater = enter(client, study, "m2")
    rater = to_trials(client, rater)
    trial = next_trial(rater)
    good = scores_for(trial, {"c_hid": 100, "c_anc": 10, "c_sysa": 70, "c_sysb": 55})
    bad = [
        (good[:-1], "scores: must be a list of 4"),
        ([{**good[0], "score": 101}] + good[1:], "scores[0].score: must be a whole number from 0 to 100"),
        ([{**good[0], "score": 73.5}] + good[1:], "scores[0].score: must be a whole number from 0 to 100"),
        ([{**good[0], "score": True}] + good[1:], "scores[0].score"),
        (good[:1] + [{**good[1], "played": False}] + good[2:], "scores[1].played"),
        (list(reversed(good)), "scores[0]: must be {stimulus, score, played}"),
    ]
    for scores, message in bad:
        response = post(client, trial, scores)
        assert response.status_code == 400 and message in response.json()["error"], message
    assert post(client, trial, good).status_code == 201
    assert trial.response.scores == [{**g, "score": float(g["score"])} for g in good]


def test_export_has_one_row_per_rater_page_and_condition(item_set, client):
    study = mushra_study(item_set)
    _, rater = enter(client, study, "m3")
    rater = to_trials(client, rater)
    given = {"c_hid": 95, "c_anc": 12, "c_sysa": 71, "c_sysb": 40}
    while (trial := next_trial(rater)) is not None:
        assert post(client, trial, scores_for(trial, given)).status_code == 201
        rater.refresh_from_db()
    assert rater.state == DONE
    frame = study_frame(study)
    assert list(frame.columns) == KIND.export_columns + SOURCE_COLUMNS
    assert len(frame) == 3 * 4
    assert set(frame["kind"]) == {"mushra"} and set(frame["rater"]) == {"r000"}
    for row in frame.itertuples():
        assert row.score == given[row.condition] and row.played
        assert row.role == ROLE[row.condition]
    assert dict(zip(frame["condition"], frame["condition_display"]))["c_sysa"] == "System A"
    first_page = frame[frame["trial_index"] == frame["trial_index"].min()]
    page = Trial.objects.get(rater=rater, index=int(first_page["trial_index"].iloc[0]))
    assert list(first_page["stimulus"]) == page.stimuli and list(first_page["position"]) == [0, 1, 2, 3]
    assert set(first_page["reference"]) == {page.stimulus_id}
    assert study_design(study)["options"] == {"screening": {"hidden_reference_min": 90.0, "max_fraction_below": 0.15}}


@pytest.mark.parametrize("layout", ["switch", "side_by_side"])
def test_page_shows_a_labelled_reference_and_lettered_sliders_and_no_condition_names(item_set, client, layout):
    study = mushra_study(item_set, layout=layout)
    _, rater = enter(client, study, f"m-{layout}")
    rater = to_trials(client, rater)
    trial = next_trial(rater)
    page = client.get(reverse("rater_home", args=[rater.token])).content.decode()
    assert f'data-layout="{layout}"' in page and 'id="play-ref"' in page and "mushra.js" in page
    for letter in "abcd":
        assert f'id="score-{letter}"' in page and f'id="play-{letter}"' in page
    assert page.count('class="stimulus"') == 5
    assert reverse("stimulus_media", args=[trial.stimulus_id]) in page
    positions = [page.index(f'data-stimulus="{s}"') for s in trial.stimuli]
    assert positions == sorted(positions)  # sliders in the trial's recorded order
    for name in ("c_hid", "c_anc", "c_sysa", "c_sysb", "c_ref", "Hidden reference", "Low anchor", "System A",
                 "hidden_reference", "anchor"):
        assert name not in page


def test_a_study_with_mushra_kind_is_validated_by_full_clean(item_set):
    study = mushra_study(item_set, layout="spiral")
    with pytest.raises(ValidationError, match="design.mushra.layout"):
        study.full_clean()


def test_a_hidden_reference_byte_identical_to_the_reference_is_refused(item_set, client):
    from stimuli.models import Stimulus

    ref = Stimulus.objects.get(stimulus_set=item_set, sentence="item1", condition="c_ref")
    Stimulus.objects.filter(stimulus_set=item_set, sentence="item1", condition="c_hid").update(checksum=ref.checksum)
    study = mushra_study(item_set)
    response, rater = enter(client, study, "m-same")
    assert response.status_code == 404 and rater is None  # "not open yet", and the reason is logged
    stimuli = [{"id": s.id, "condition": s.condition, "item": s.sentence, "speaker": s.speaker,
                "sentence": s.sentence, "mismatched": False, "checksum": s.checksum}
               for s in Stimulus.objects.filter(stimulus_set=item_set)]
    with pytest.raises(ValueError, match="item 'item1': the hidden reference \\(c_hid\\) is byte-identical"):
        KIND.build_trials(stimuli, study.config, study.seed, 0)


def test_audio_stimuli_get_audio_players_on_the_page(item_set, client):
    from stimuli.models import Stimulus

    Stimulus.objects.filter(stimulus_set=item_set).update(media_kind="audio")
    study = mushra_study(item_set, layout="switch")
    _, rater = enter(client, study, "m-audio")
    rater = to_trials(client, rater)
    page = client.get(reverse("rater_home", args=[rater.token])).content.decode()
    assert page.count('<audio class="stimulus"') == 5 and "<video" not in page
