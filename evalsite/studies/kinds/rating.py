"""Rating: one stimulus per page, one slider (the paper's naturalness study, Sec. VI-C, Fig. 7a)."""

from .base import (MAX_COUNT, Option, OptionError, StudyKind, TrialSpec, integer, is_number, localized_text, number,
                   on_step, score_value)

SCALE_KEYS = ("min", "max", "step", "labels", "ticks")
# A slider's ends and resolution: wide enough for any published scale (MUSHRA's 0-100, a 0.01 step on
# 0-5), bounded so max - min and the positions between them stay ordinary floats.
MAX_SCALE_END = 1e9
MAX_SCALE_STEPS = 1_000_000
DEFAULT_SCALE = {"min": 0.0, "max": 5.0, "step": 0.01, "labels": ["less natural", "more natural"], "ticks": []}


def scale(key, value):
    """The slider: range, step, the two end labels and optional evenly spaced tick labels."""
    if not isinstance(value, dict):
        raise OptionError(key, "must be a mapping with min, max, step, labels, ticks")
    unknown = sorted(set(value) - set(SCALE_KEYS))
    if unknown:
        raise OptionError(f"{key}.{unknown[0]}", f"unknown scale field; known: {', '.join(SCALE_KEYS)}")
    merged = {**DEFAULT_SCALE, **value}
    out = {name: number(-MAX_SCALE_END, MAX_SCALE_END)(f"{key}.{name}", merged[name]) for name in ("min", "max")}
    out["step"] = number()(f"{key}.step", merged["step"])
    if out["min"] >= out["max"]:
        raise OptionError(f"{key}.max", f"must be above min ({out['min']:g}), got {out['max']:g}")
    if not 0 < out["step"] <= out["max"] - out["min"]:
        raise OptionError(f"{key}.step", f"must be above 0 and at most max - min, got {out['step']:g}")
    if (out["max"] - out["min"]) / out["step"] > MAX_SCALE_STEPS:
        raise OptionError(f"{key}.step", f"gives more than {MAX_SCALE_STEPS:,} positions from min to max, "
                                         f"got {out['step']:g}")
    labels = merged["labels"]
    if not (isinstance(labels, list) and len(labels) == 2):
        raise OptionError(f"{key}.labels", "must be two texts: the low end's label, then the high end's")
    label = localized_text(100)
    labels = [label(f"{key}.labels[{i}]", x) for i, x in enumerate(labels)]
    ticks = merged["ticks"] or []
    if not isinstance(ticks, list) or len(ticks) == 1:
        raise OptionError(f"{key}.ticks", "must be a list of at least two texts, spaced evenly from min to max")
    ticks = [label(f"{key}.ticks[{i}]", x) for i, x in enumerate(ticks)]
    return {**out, "labels": labels, "ticks": ticks}


class RatingKind(StudyKind):
    name = "rating"
    label = "Rating (slider)"
    template = "studies/rating_trial.html"
    options = [
        Option("stimuli_per_rater", "design.rating", 0, integer(0, MAX_COUNT), "stimuli each rater rates (0: all)"),
        Option("repeat_tolerance", "design.rating", 1.0, number(0), "a repeat passes within this distance"),
        Option("question", "design.rating", "How natural does the behaviour look?", localized_text(300, allow_empty=False)),
        Option("scale", "design.rating", DEFAULT_SCALE, scale),
    ]
    media_fields = ["stimulus_id"]
    export_columns = [
        "rater", "study", "session", "trial_index", "stimulus", "condition", "sentence", "speaker", "emotion",
        "mismatched", "training_speaker", "score", "response_time_ms", "played_to_end", "playback_failed",
        "attention_check", "attention_passed", "seed", "design_hash", "item", "kind", "condition_display",
        "too_fast",
    ]

    def plan(self, stimuli, config, rng, study_seed, rater_index, coverage):
        ids = sorted(s["id"] for s in stimuli)
        if not ids:
            raise ValueError("the stimulus set has no stimuli in the study's conditions and items")
        k = int(config["stimuli_per_rater"]) or len(ids)
        if k < len(ids):
            noise = rng.random(len(ids))
            ids = [ids[i] for i in sorted(range(len(ids)), key=lambda i: (coverage.get(ids[i], 0), noise[i]))[:k]]
        if config["order"] == "random":
            # One shuffle of everything interleaves the mismatched stimuli at random positions.
            main = [TrialSpec(session=0, stimulus=ids[i]) for i in rng.permutation(len(ids))]
        else:  # item by item, each in the study's condition order
            rank = {c["name"]: i for i, c in enumerate(config["conditions"])}
            by_id = {s["id"]: s for s in stimuli}

            def place(sid):
                s = by_id[sid]
                return (s.get("item") or s["sentence"], rank.get(s["condition"], len(rank)), s["condition"], sid)

            main = [TrialSpec(session=0, stimulus=sid) for sid in sorted(ids, key=place)]
        practice = [TrialSpec(session=0, stimulus=ids[i]) for i in rng.integers(0, len(ids), int(config["practice"]))]
        ends = [config["scale"]["min"], config["scale"]["max"]]

        def instructed(_session):
            return TrialSpec(
                session=0, stimulus=ids[int(rng.integers(len(ids)))], attention_check="instructed",
                instructed_score=float(rng.choice(ends)),
            )

        def repeated(original):
            return TrialSpec(session=0, stimulus=original.stimulus, attention_check="repeat")

        return practice, main, instructed, repeated

    def clean_answer(self, trial, payload, config):
        low, high = config["scale"]["min"], config["scale"]["max"]
        score = payload.get("score")
        if not is_number(score) or not low <= score <= high:
            raise ValueError(f"score: must be a number from {low:g} to {high:g}")
        step = config["scale"]["step"]
        if not on_step(score, low, step):   # the slider gives no other value: a script's, refused, not rounded
            raise ValueError(f"score: must be {low:g} plus a whole number of steps of {step:g}, got {score!r}")
        return {"score": score_value(score)}

    def attention_verdict(self, trial, fields, first, config):
        span = config["scale"]["max"] - config["scale"]["min"]
        if trial.attention_check == "instructed":
            return abs(fields["score"] - trial.instructed_score) <= 0.1 * span
        if trial.attention_check == "repeat" and first is not None:
            return abs(fields["score"] - first.score) <= float(config["repeat_tolerance"])
        return None

    def trial_context(self, trial, config, urls):
        s = config["scale"]
        target = {s["min"]: s["labels"][0], s["max"]: s["labels"][1]}.get(trial.instructed_score)
        return {"videos": [{"label": "", "url": urls[0]}], "question": config["question"], "scale": s,
                "start": s["min"] + round((s["max"] - s["min"]) / 2 / s["step"]) * s["step"],
                "instructed_target": target}

    def export_row(self, response, config):
        stimulus = response.trial.stimulus
        return {
            "stimulus": stimulus.id, "condition": stimulus.condition, "sentence": stimulus.sentence,
            "speaker": stimulus.speaker, "emotion": stimulus.emotion, "mismatched": stimulus.mismatched,
            "training_speaker": stimulus.training_speaker, "score": response.score,
            "played_to_end": response.played_to_end, "item": stimulus_item(stimulus),
        }


def stimulus_item(stimulus):
    """The manifest item a stimulus belongs to; the paper's stimuli have their sentence as item."""
    return getattr(stimulus, "item", "") or stimulus.sentence


KIND = RatingKind()
