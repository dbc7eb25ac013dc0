"""ACR: absolute category rating, one stimulus per page on the five labelled categories of ITU-T P.808/P.910.

Excellent 5, Good 4, Fair 3, Poor 2, Bad 1 (P.808 Table 1 / P.910 ACR). The trial lists are the rating
kind's (same seeded draw, practice, checks); only the answer is a category instead of a slider position.
"""
from .base import MAX_COUNT, Option, OptionError, integer, number, score_value
from ._labels import text_list, text_or_map
from .rating import RatingKind, stimulus_item

ACR_LABELS = ["Excellent", "Good", "Fair", "Poor", "Bad"]  # values 5, 4, 3, 2, 1
ACR_VALUES = [5, 4, 3, 2, 1]


class AcrKind(RatingKind):
    name = "acr"
    label = "ACR (five categories, ITU-T P.808/P.910)"
    template = "studies/acr_trial.html"
    options = [
        Option("stimuli_per_rater", "design.acr", 0, integer(0, MAX_COUNT), "stimuli each rater rates (0: all)"),
        Option("repeat_tolerance", "design.acr", 1.0, number(0, 4), "a repeat passes within this many categories"),
        Option("question", "design.acr", "How would you rate the overall quality of this video?", text_or_map(300)),
        Option("labels", "design.acr", ACR_LABELS, text_list(5), "the five categories, Excellent (5) first"),
    ]
    export_columns = RatingKind.export_columns

    def check_config(self, config):
        if config["repeat_tolerance"] != int(config["repeat_tolerance"]):
            raise OptionError("design.acr.repeat_tolerance", "must be a whole number of categories")

    def plan(self, stimuli, config, rng, study_seed, rater_index, coverage):
        # The rating kind's draw; instructed checks ask for one of the two ends, Bad (1) or Excellent (5).
        return super().plan(stimuli, {**config, "scale": {"min": 1.0, "max": 5.0}}, rng, study_seed,
                            rater_index, coverage)

    def clean_answer(self, trial, payload, config):
        score = payload.get("score")
        if isinstance(score, bool) or score not in ACR_VALUES:
            raise ValueError("score: must be one of the categories 1, 2, 3, 4, 5")
        return {"score": score_value(score)}

    def attention_verdict(self, trial, fields, first, config):
        if trial.attention_check == "instructed":
            return fields["score"] == trial.instructed_score
        if trial.attention_check == "repeat" and first is not None:
            return abs(fields["score"] - first.score) <= float(config["repeat_tolerance"])
        return None

    def trial_context(self, trial, config, urls):
        categories = [{"value": v, "label": label, "key": str(v)} for v, label in zip(ACR_VALUES, config["labels"])]
        target = {5.0: config["labels"][0], 1.0: config["labels"][4]}.get(trial.instructed_score)
        return {"videos": [{"label": "", "url": urls[0]}], "question": config["question"],
                "categories": categories, "instructed_target": target}

    def export_row(self, response, config):
        row = super().export_row(response, config)
        row["item"] = stimulus_item(response.trial.stimulus)
        return row


KIND = AcrKind()
