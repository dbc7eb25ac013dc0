"""Preference: two stimuli of one item side by side, a forced choice (the paper's Sec. VI-C, Fig. 7b)."""
import numpy as np

from .base import MAX_COUNT, Option, OptionError, StudyKind, TrialSpec, boolean, integer, localized_text, one_of
from .rating import stimulus_item

PAPER_PAIRS = [["jdbn3", "separate"], ["original", "separate"], ["original", "jdbn3"]]
LEFT, RIGHT, NONE = "left", "right", "none"


def pair_list(key, value):
    if not isinstance(value, list) or not value:
        raise OptionError(key, "must be a non-empty list of [condition, condition] pairs")
    for i, pair in enumerate(value):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(c, str) and c for c in pair)) or pair[0] == pair[1]:
            raise OptionError(f"{key}[{i}]", f"must be two different condition names, got {pair!r}")
    seen = [frozenset(p) for p in value]
    if len(set(seen)) != len(seen):
        raise OptionError(key, "lists a pair twice")
    return [list(p) for p in value]


def pair_design_options(section: str) -> list[Option]:
    """The options of every A/B kind's design: which pairs, on how many items, and left/right balance."""
    return [
        Option("pairs", section, PAPER_PAIRS, pair_list, "condition pairs compared on each item"),
        Option("sentences", section, 25, integer(0, MAX_COUNT),
               "items drawn from the study seed, the same for every rater (0: all)"),
        Option("balance", section, "counterbalanced", one_of("counterbalanced", "random", "fixed"),
               "left/right: mirrored per couple of raters, a coin per trial, or first condition left"),
    ]


def sentence_pairs(stimuli, pairs):
    """(item key, pair index, {condition: stimulus id}) for each item that has both conditions of a pair.

    The key is (speaker, item); the paper's stimuli have their sentence as item, imported ones no speaker.
    """
    by_sentence = {}
    for s in stimuli:
        if not s["mismatched"]:
            item = s.get("item") or s["sentence"]
            by_sentence.setdefault((s["speaker"], item), {})[s["condition"]] = s["id"]
    return [
        (key, p, by_sentence[key])
        for key in sorted(by_sentence)
        for p, (a, b) in enumerate(pairs)
        if a in by_sentence[key] and b in by_sentence[key]
    ]


def pair_name(pairs, a, b):
    """The configured name of the pair {a, b}, e.g. "jdbn3-separate", whatever side each was on."""
    for first, second in pairs:
        if {first, second} == {a, b}:
            return f"{first}-{second}"
    return f"{a}-{b}"


class PreferenceKind(StudyKind):
    name = "preference"
    label = "Preference (A/B)"
    template = "studies/preference_trial.html"
    options = pair_design_options("design.preference") + [
        Option("allow_no_preference", "design.preference", False, boolean),
        Option("question", "design.preference", "Which video shows more realistic behaviour?", localized_text(300, allow_empty=False)),
    ]
    media_fields = ["left_id", "right_id"]
    export_columns = [
        "rater", "study", "session", "trial_index", "sentence", "speaker", "pair", "left", "right",
        "left_stimulus", "right_stimulus", "chosen", "chosen_side", "response_time_ms", "playback_failed",
        "attention_check", "attention_passed", "seed", "design_hash", "item", "kind", "too_fast",
    ]

    def plan(self, stimuli, config, rng, study_seed, rater_index, coverage):
        pairs = config["pairs"]
        units = sentence_pairs(stimuli, pairs)
        sentences = sorted({key for key, _, _ in units})
        if not sentences:
            raise ValueError(f"no sentence has the conditions of any pair {pairs}")
        n = int(config["sentences"]) or len(sentences)
        if n < len(sentences):
            # The same sentences for every rater: drawn from the study seed, not the rater's.
            chosen = np.random.default_rng(int(study_seed)).choice(len(sentences), n, replace=False)
            keep = {sentences[i] for i in chosen}
            units = [u for u in units if u[0] in keep]
        flip = self._sides(config["balance"], len(units), study_seed, rater_index)

        def placed(unit, swap):
            _, p, ids = unit
            a, b = ids[pairs[p][0]], ids[pairs[p][1]]
            return (b, a) if swap else (a, b)

        main = []
        for u, swap in zip(units, flip):
            left, right = placed(u, swap)
            main.append(TrialSpec(session=0, left=left, right=right))
        if config["order"] == "random":
            main = [main[i] for i in rng.permutation(len(main))]

        def random_unit():
            left, right = placed(units[int(rng.integers(len(units)))], bool(rng.integers(2)))
            return TrialSpec(session=0, left=left, right=right)

        practice = [random_unit() for _ in range(int(config["practice"]))]

        def instructed(_session):
            trial = random_unit()
            trial.attention_check, trial.instructed_side = "instructed", str(rng.choice([LEFT, RIGHT]))
            return trial

        def repeated(original):
            # Sides swapped: a consistent rater picks the same condition, not the same side.
            return TrialSpec(session=0, left=original.right, right=original.left, attention_check="repeat")

        return practice, main, instructed, repeated

    @staticmethod
    def _sides(balance, n, study_seed, rater_index):
        """True where the pair's second condition goes left."""
        if balance == "fixed":
            return np.zeros(n, dtype=bool)
        if balance == "random":
            coin = np.random.default_rng(np.random.SeedSequence([int(study_seed), 2, rater_index])).random(n)
            return coin < 0.5
        # A random pattern per couple of raters, mirrored for the second of the couple, so each pair
        # is shown first-condition-left to exactly half of every two consecutive raters.
        pattern = np.random.default_rng(np.random.SeedSequence([int(study_seed), 1, rater_index // 2])).random(n)
        return (pattern < 0.5) ^ bool(rater_index % 2)

    def clean_answer(self, trial, payload, config):
        side = payload.get("side")
        allowed = [LEFT, RIGHT] + ([NONE] if config.get("allow_no_preference") else [])
        if side not in allowed:
            raise ValueError(f"side: must be one of {', '.join(allowed)}")
        return {"side": side}

    def attention_verdict(self, trial, fields, first, config):
        if trial.attention_check == "instructed":
            return fields["side"] == trial.instructed_side
        if trial.attention_check == "repeat" and first is not None:
            # Sides are swapped in the repeat, so the same choice of video means the opposite side.
            return fields["side"] == {LEFT: RIGHT, RIGHT: LEFT, NONE: NONE}[first.side]
        return None

    def trial_context(self, trial, config, urls):
        return {"videos": [{"label": "A", "url": urls[0]}, {"label": "B", "url": urls[1]}],
                "question": config["question"], "allow_none": bool(config["allow_no_preference"])}

    def export_row(self, response, config):
        left, right = response.trial.left, response.trial.right
        chosen = {LEFT: left.condition, RIGHT: right.condition, NONE: "none"}.get(response.side, "")
        return {
            "sentence": left.sentence, "speaker": left.speaker,
            "pair": pair_name(config["pairs"], left.condition, right.condition), "left": left.condition,
            "right": right.condition, "left_stimulus": left.id, "right_stimulus": right.id,
            "chosen": chosen, "chosen_side": response.side, "item": stimulus_item(left),
        }


KIND = PreferenceKind()
