"""Tidy tables of answered trials, one row per trial (practice excluded), for analysis and export.

Each kind names its columns (``StudyKind.export_columns``) and fills its part of a row; the columns
every row has (rater, session, checks, seed, design hash, kind) are filled here. Analysis gets these
frames plus ``study_conditions`` and ``study_design`` (the study's condition list, kind and hash).
"""
import math
import re

import pandas as pd

from .assignment import study_conditions, study_config
from .kinds import get_kind
from .models import Response
from .studyfile import study_design_hash

PLAYBACK_COLUMNS = ["plays", "stalls", "playback_errors", "visibility_changes"]
# Every row says whether its numbers are synthetic: the stimuli come from a synthetic corpus, or the rater
# was simulated (the external ids simulate.py gives, "sim-<seed>-<i>", after any platform prefix).
SOURCE_COLUMNS = ["synthetic_corpus", "simulated_rater"]
SIMULATED_RATER = re.compile(r"(^|:)sim-")
# The columns of a study's frame (study_frame), by kind
RATING_COLUMNS = get_kind("rating").export_columns + SOURCE_COLUMNS
PREFERENCE_COLUMNS = get_kind("preference").export_columns + SOURCE_COLUMNS


def rater_label(rater):
    """How exports name a rater: by arrival order, never by the secret token or platform id."""
    return f"r{rater.index:03d}"


def playback_summary(log):
    """Counts of plays, stalls (waiting/stalled), playback errors and tab-visibility changes."""
    types = [event.get("type") for event in log if isinstance(event, dict)]
    return {
        "plays": types.count("play"),
        "stalls": types.count("waiting") + types.count("stalled"),
        "playback_errors": types.count("error"),
        "visibility_changes": types.count("visibility"),
    }


def study_design(study) -> dict:
    """What analysis needs besides the frames: kind, design hash and the condition list."""
    return {"study": study.slug, "kind": study.kind, "design_hash": study_design_hash(study),
            "conditions": study_conditions(study),
            "options": get_kind(study.kind).analysis_options(study_config(study))}


def _responses(study):
    return (
        Response.objects.filter(trial__rater__study=study, trial__session__gt=0)
        .select_related("trial__rater", "trial__stimulus", "trial__left", "trial__right")
        .order_by("trial__rater__index", "trial__index")
    )


def has_answers(study) -> bool:
    """Whether the study has an answered trial its frames would show (practice left out)."""
    return _responses(study).exists()


def _common(study, response):
    trial, rater = response.trial, response.trial.rater
    return {
        "rater": rater_label(rater), "study": study.slug, "session": trial.session, "trial_index": trial.index,
        "response_time_ms": response.response_time_ms, "playback_failed": response.playback_failed,
        "attention_check": trial.attention_check, "attention_passed": response.attention_passed,
        "too_fast": response.too_fast,
        "seed": rater.seed, "design_hash": rater.design_hash, "kind": study.kind,
        "synthetic_corpus": study.stimulus_set.corpus_synthetic,
        "simulated_rater": bool(SIMULATED_RATER.search(rater.external_id)),
    }


def study_frame(study, with_playback=False):
    """The study's answers in its kind's columns (plus the playback counts when asked)."""
    kind, config = get_kind(study.kind), study_config(study)
    display = {c["name"]: c["display"] for c in study_conditions(study)}
    rows = []
    conditions = study_conditions(study)
    for response in _responses(study):
        for part in kind.export_rows(response, config, conditions):
            row = {**_common(study, response), **part, **playback_summary(response.log)}
            if "condition_display" in kind.export_columns:
                row["condition_display"] = display.get(row["condition"], row["condition"])
            rows.append(row)
    columns = kind.export_columns + SOURCE_COLUMNS + (PLAYBACK_COLUMNS if with_playback else [])
    frame = pd.DataFrame(rows, columns=columns)
    frame["attention_passed"] = frame["attention_passed"].astype(object)
    if "score" in frame:
        frame["score"] = frame["score"].astype(float)
    return frame


def ratings_frame(study, with_playback=False):
    return study_frame(study, with_playback)


def preferences_frame(study, with_playback=False):
    return study_frame(study, with_playback)


QUESTIONNAIRE_COLUMNS = ["rater", "study", "questionnaire", "question", "question_text", "answer", "value", "type",
                         "design_hash"]


# What a spreadsheet runs as a formula when a cell starts with it (OWASP, "CSV Injection").
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def spreadsheet_text(text: str) -> str:
    """Text as a cell a spreadsheet shows and never runs: one that would start a formula (=HYPERLINK(...),
    +cmd, @SUM) gets a leading apostrophe, as OWASP advises, unless it is a plain number (-1.5 is read as one,
    and stays one); the database keeps it as typed."""
    if not text.startswith(FORMULA_STARTS):
        return text
    try:
        if math.isfinite(float(text)):
            return text
    except ValueError:
        pass
    return "'" + text


def questionnaire_frame(study):
    """One row per (rater, question): the answer text (choices joined with ';') and the number where there is one."""
    from .models import QuestionnaireAnswer
    from .questionnaires import english, items_for

    config = study_config(study)
    items = {(phase, item["id"]): item for phase in ("pre", "post") for item in items_for(config, phase)}
    rows = []
    answers = (QuestionnaireAnswer.objects.filter(rater__study=study).select_related("rater")
               .order_by("rater__index", "-questionnaire", "position"))  # "pre" before "post"
    for a in answers:
        item = items.get((a.questionnaire, a.question), {})
        rows.append({
            "rater": rater_label(a.rater), "study": study.slug, "questionnaire": a.questionnaire,
            # every text cell: option values and question texts are the researcher's, and an answer to an
            # item no longer in the config has no type to say it is not free text
            "question": a.question, "question_text": spreadsheet_text(english(item.get("text", ""))),
            "answer": spreadsheet_text(a.answer),
            "value": a.value, "type": item.get("type", ""), "design_hash": a.rater.design_hash,
        })
    frame = pd.DataFrame(rows, columns=QUESTIONNAIRE_COLUMNS)
    frame["value"] = frame["value"].astype(float)
    return frame
