"""CMOS: two stimuli of one item, A and B, rated on the seven-point comparison scale (CCR, ITU-T P.800 Annex E).

Beside the plain forced choice of the preference kind: the rater says which is better and by how much,
from "A much better" (-3) through "About the same" (0) to "B much better" (+3). The stored score is how
much better the RIGHT stimulus (B) is than the LEFT one (A), so a positive score means B was better; the
side (left/right/none) is derived from its sign, so preference analyses read a CMOS study too. Pairs,
items, left/right balancing and checks are the preference kind's.
"""
from .base import Option, number, score_value
from ._labels import text_list, text_or_map
from .preference import LEFT, NONE, RIGHT, PreferenceKind, pair_design_options

CCR_VALUES = [-3, -2, -1, 0, 1, 2, 3]
CCR_LABELS = ["A much better", "A better", "A slightly better", "About the same", "B slightly better", "B better",
              "B much better"]


def side_of(score):
    return RIGHT if score > 0 else LEFT if score < 0 else NONE


class CmosKind(PreferenceKind):
    name = "cmos"
    label = "CMOS (A/B on the -3..+3 comparison scale)"
    template = "studies/cmos_trial.html"
    options = pair_design_options("design.cmos") + [
        Option("question", "design.cmos", "Which video is better, and by how much?", text_or_map(300)),
        Option("labels", "design.cmos", CCR_LABELS, text_list(7), "the seven categories, -3 (A much better) first"),
        Option("repeat_tolerance", "design.cmos", 1.0, number(0, 6), "a swapped repeat passes within this distance"),
    ]
    export_columns = PreferenceKind.export_columns + ["score"]

    def clean_answer(self, trial, payload, config):
        score = payload.get("score")
        if isinstance(score, bool) or score not in CCR_VALUES:
            raise ValueError("score: must be a whole number from -3 to 3 (how much better B is than A)")
        return {"score": score_value(score), "side": side_of(score)}

    def attention_verdict(self, trial, fields, first, config):
        if trial.attention_check == "instructed":
            # Asked for "A much better" (left) or "B much better" (right): the end of that side.
            return fields["score"] == (-3.0 if trial.instructed_side == LEFT else 3.0)
        if trial.attention_check == "repeat" and first is not None and first.score is not None:
            # Sides are swapped in the repeat: the same judgement is the opposite score.
            return abs(fields["score"] + first.score) <= float(config["repeat_tolerance"])
        return None

    def trial_context(self, trial, config, urls):
        categories = [{"value": v, "label": label} for v, label in zip(CCR_VALUES, config["labels"])]
        target = {LEFT: config["labels"][0], RIGHT: config["labels"][6]}.get(trial.instructed_side)
        return {"videos": [{"label": "A", "url": urls[0]}, {"label": "B", "url": urls[1]}],
                "question": config["question"], "categories": categories, "instructed_target": target}

    def export_row(self, response, config):
        return {**super().export_row(response, config), "score": response.score}


KIND = CmosKind()
