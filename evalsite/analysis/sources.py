"""Tidy tables from studies in the database (evalsite.studies.export), with what labels them and the design
analysis needs (the study's condition list, pairs, kind, design hash, scale)."""
import pandas as pd

from evalsite.studies.export import SIMULATED_RATER, questionnaire_frame, study_design, study_frame

from .mushra import MushraScreening

# Which analysis table each study kind's export feeds.
TABLE_OF_KIND = {"rating": "ratings", "acr": "ratings", "preference": "preferences", "mushra": "mushra",
                 "cmos": "cmos"}


def study_label(study):
    """(label, synthetic): the corpus, and whether the corpus is synthetic or any rater simulated."""
    stimulus_set = study.stimulus_set
    simulated = sum(1 for e in study.raters.values_list("external_id", flat=True) if SIMULATED_RATER.search(e))
    parts = [f"{'synthetic corpus ' if stimulus_set.corpus_synthetic else ''}{stimulus_set.corpus_id}"]
    if simulated:
        parts.append(f"{simulated} simulated raters")
    return ", ".join(parts), bool(stimulus_set.corpus_synthetic or simulated)


def _table_of(study):
    table = TABLE_OF_KIND.get(study.kind)
    if table is None:
        raise ValueError(f"study {study.slug}: no analysis for kind {study.kind!r} (known: {', '.join(TABLE_OF_KIND)})")
    return table


def study_tables(studies):
    """({table: frame}, label, synthetic) over the studies; with several studies raters are named
    ``<study slug>/<rater>`` (each study's raters are its own people)."""
    found, labels, synthetic = {}, [], False
    for study in studies:
        table = _table_of(study)
        frame = study_frame(study)
        extra = questionnaire_frame(study)
        if len(studies) > 1:
            frame["rater"] = study.slug + "/" + frame["rater"].astype(str)
            extra["rater"] = study.slug + "/" + extra["rater"].astype(str)
        found.setdefault(table, []).append(frame)
        found.setdefault("questionnaire", []).append(extra)
        label, fake = study_label(study)
        labels.append(label if len(studies) == 1 else f"{study.slug}: {label}")
        synthetic |= fake
    tables = {k: _concat(v) for k, v in found.items()}
    return {k: v for k, v in tables.items() if v is not None}, "; ".join(labels), synthetic


def study_frames(studies):
    """(ratings or None, preferences or None, label, synthetic) over rating and preference studies together."""
    tables, label, synthetic = study_tables(studies)
    return tables.get("ratings"), tables.get("preferences"), label, synthetic


def design_kwargs(studies):
    """What ``report.analyze`` takes besides the frames: conditions, pairs, kind, design hash, preset, scale.

    Several studies (the paper's rating and preference studies) share one condition list when they agree;
    the design hash then lists each study's."""
    designs = [study_design(s) for s in studies]
    conditions = designs[0]["conditions"]
    if any([c["name"] for c in d["conditions"]] != [c["name"] for c in conditions] for d in designs[1:]):
        conditions = None  # different condition lists: derive the union from the data
    pairs = next((s.config.get("pairs") for s in studies if (s.config or {}).get("pairs")), None)
    scale = next((s.config.get("scale") for s in studies if s.kind in ("rating", "acr") and
                  isinstance((s.config or {}).get("scale"), dict)), None)
    score_range = (float(scale["min"]), float(scale["max"])) if scale and {"min", "max"} <= set(scale) else None
    if any(s.kind == "acr" for s in studies):
        score_range = (1.0, 5.0)
    hashes = [d["design_hash"] for d in designs]
    extra = {}
    # The kind's analysis options (export.study_design): MUSHRA's post-screening thresholds.
    screening = next((d.get("options", {}).get("screening") for d in designs if d["kind"] == "mushra"
                      and isinstance(d.get("options", {}).get("screening"), dict)), None)
    if screening:  # the study file's BS.1534 thresholds (design.mushra.screening)
        extra["mushra_rules"] = MushraScreening(
            reference_below=float(screening.get("hidden_reference_min", MushraScreening.reference_below)),
            max_share=float(screening.get("max_fraction_below", MushraScreening.max_share)),
            mid_anchor_above=float(screening.get("mid_anchor_max", MushraScreening.mid_anchor_above)))
    return {**extra, "conditions": conditions, "pairs": pairs, "kind": ",".join(d["kind"] for d in designs),
            "design_hash": hashes[0] if len(hashes) == 1 else "; ".join(f"{s.slug}: {h}" for s, h in zip(studies, hashes)),
            "score_range": score_range}


def _concat(frames):
    frames = [f for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True) if frames else None
