"""Tidy tables from studies in the database (evalsite.studies.export), with what labels them."""
import re

import pandas as pd

from evalsite.studies.export import preferences_frame, ratings_frame
from evalsite.studies.models import RATING

SIMULATED_RATER = re.compile(r"(^|:)sim-")


def study_label(study):
    """(label, synthetic): the corpus, and whether the corpus is synthetic or any rater simulated."""
    stimulus_set = study.stimulus_set
    simulated = sum(1 for e in study.raters.values_list("external_id", flat=True) if SIMULATED_RATER.search(e))
    parts = [f"{'synthetic corpus ' if stimulus_set.corpus_synthetic else ''}{stimulus_set.corpus_id}"]
    if simulated:
        parts.append(f"{simulated} simulated raters")
    return ", ".join(parts), bool(stimulus_set.corpus_synthetic or simulated)


def study_frames(studies):
    """(ratings or None, preferences or None, label, synthetic) over rating and preference studies together.

    With several studies, raters are named ``<study slug>/<rater>``: each study's raters are its own people.
    """
    ratings, preferences, labels, synthetic = [], [], [], False
    for study in studies:
        frame = ratings_frame(study) if study.kind == RATING else preferences_frame(study)
        if len(studies) > 1:
            frame["rater"] = study.slug + "/" + frame["rater"].astype(str)
        (ratings if study.kind == RATING else preferences).append(frame)
        label, fake = study_label(study)
        labels.append(label if len(studies) == 1 else f"{study.slug}: {label}")
        synthetic |= fake
    return _concat(ratings), _concat(preferences), "; ".join(labels), synthetic


def _concat(frames):
    frames = [f for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True) if frames else None
