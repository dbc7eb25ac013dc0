"""MUSHRA: one item per page, N conditions rated together against a labelled reference (ITU-R BS.1534-3).

The study's conditions name the roles: exactly one ``reference`` (played from the labelled Reference
button, not rated), one ``hidden_reference`` (a separate stimulus of the same content, rated among the
others), at most one ``low_anchor`` and one ``mid_anchor`` (BS.1534-3's two anchors), any number of
other ``anchor`` and plain conditions. Each page rates every non-reference condition
of one item on a 0-100 slider with the five quality bands of BS.1534 (Excellent ... Bad); the rater
switches freely between them, and every one must be played before the page can be submitted.

Layouts: ``switch`` (one player; the buttons switch between the stimuli at the same time position, as
webMUSHRA does) and ``side_by_side`` (all videos visible at once, each with its slider: HEMVIP, the
GENEA challenge's layout). The condition order on a page is drawn from the rater's seed and stored
with the trial (``Trial.stimuli``), so the export and a rebuild show exactly what the rater saw.

Post-screening (BS.1534-3 Sec. 4.1.2): a rater who rates the hidden reference below 90, or the mid-range
anchor (role ``mid_anchor``) above 90, on more than 15% of the items is excluded (evalsite/analysis/mushra.py);
the thresholds are options (``screening``). ``low_anchor`` names the low-range anchor, ``anchor`` any other.
"""
from .base import (
    COMMON_OPTIONS, MAX_COUNT, Option, OptionError, StudyKind, TrialSpec, integer, is_number, number, on_step, one_of,
    score_value,
)
from ._labels import text_list, text_or_map
from .rating import stimulus_item

BANDS = ["Excellent", "Good", "Fair", "Poor", "Bad"]  # 100-80, 80-60, 60-40, 40-20, 20-0
LAYOUTS = ("switch", "side_by_side")
SCREENING_KEYS = ("hidden_reference_min", "mid_anchor_max", "max_fraction_below")
# mid_anchor_max (90 when absent, evalsite/analysis/mushra.py) is not filled in: a default added to the
# options would change the design hash of every MUSHRA study made before it.
DEFAULT_SCREENING = {"hidden_reference_min": 90.0, "max_fraction_below": 0.15}
LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


def screening(key, value):
    if not isinstance(value, dict) or set(value) - set(SCREENING_KEYS):
        raise OptionError(key, f"must be a mapping with {', '.join(SCREENING_KEYS)}")
    merged = {**DEFAULT_SCREENING, **value}
    out = {"hidden_reference_min": number(0, 100)(f"{key}.hidden_reference_min", merged["hidden_reference_min"]),
           "max_fraction_below": number(0, 1)(f"{key}.max_fraction_below", merged["max_fraction_below"])}
    if "mid_anchor_max" in merged:
        out["mid_anchor_max"] = number(0, 100)(f"{key}.mid_anchor_max", merged["mid_anchor_max"])
    return out


def roles(config):
    """(reference, rated condition names in file order, {name: role}) from the study's condition list."""
    conditions = config["conditions"]
    if not conditions:
        raise OptionError("design.conditions", "a MUSHRA study lists its conditions with their roles "
                          "(one reference, one hidden_reference, anchors)")
    role = {c["name"]: c["role"] for c in conditions}
    references = [n for n, r in role.items() if r == "reference"]
    hidden = [n for n, r in role.items() if r == "hidden_reference"]
    if len(references) != 1:
        raise OptionError("design.conditions", f"needs exactly one condition with role reference, got {len(references)}")
    if len(hidden) != 1:
        raise OptionError("design.conditions", "needs exactly one condition with role hidden_reference (a separate "
                          f"stimulus of the reference's content, so its URL does not give it away), got {len(hidden)}")
    for anchor in ("low_anchor", "mid_anchor"):
        if sum(r == anchor for r in role.values()) > 1:
            raise OptionError("design.conditions", f"at most one condition with role {anchor} (BS.1534-3's "
                              "low- and mid-range anchors; other anchors take the role anchor)")
    rated = [c["name"] for c in conditions if c["role"] != "reference"]
    if len(rated) < 2:
        raise OptionError("design.conditions", "needs at least two rated conditions besides the reference")
    if len(rated) > len(LETTERS):
        raise OptionError("design.conditions", f"at most {len(LETTERS)} rated conditions on one page")
    return references[0], rated, role


def config_role(config, name):
    return next((c["role"] for c in config["conditions"] if c["name"] == name), "")


class MushraKind(StudyKind):
    name = "mushra"
    label = "MUSHRA (multi-stimulus with hidden reference and anchors, ITU-R BS.1534)"
    template = "studies/mushra_trial.html"
    options = [
        Option("items_per_rater", "design.mushra", 0, integer(0, MAX_COUNT), "pages (items) each rater rates (0: all)"),
        Option("layout", "design.mushra", "switch", one_of(*LAYOUTS),
               "switch: one player, buttons switch at the same time position; side_by_side: all videos shown (HEMVIP)"),
        Option("question", "design.mushra", "Rate each video against the reference.", text_or_map(300)),
        Option("labels", "design.mushra", BANDS, text_list(5), "the five quality bands, Excellent (80-100) first"),
        Option("screening", "design.mushra", DEFAULT_SCREENING, screening,
               "post-screening: exclude raters rating the hidden reference below hidden_reference_min, or the "
               "mid_anchor above mid_anchor_max (90), on more than max_fraction_below of the items"),
    ]
    media_fields = ["stimulus_id"]
    export_columns = [
        "rater", "study", "session", "trial_index", "item", "condition", "condition_display", "role", "stimulus",
        "position", "reference", "score", "played", "response_time_ms", "playback_failed", "attention_check",
        "attention_passed", "seed", "design_hash", "kind",
    ]

    def all_options(self):
        # The hidden reference is the check on every page; instructed and repeated pages do not apply.
        common = [Option(o.key, o.section, 0, o.check, o.help) if o.key in ("instructed_per_session", "repeats") else o
                  for o in COMMON_OPTIONS]
        return common + self.options

    def check_config(self, config):
        for key in ("instructed_per_session", "repeats"):
            if config[key]:
                raise OptionError(f"design.attention.{key}", "must be 0 for MUSHRA: the hidden reference is the "
                                  "check (post-screening)")
        if config["conditions"]:
            roles(config)

    def plan(self, stimuli, config, rng, study_seed, rater_index, coverage):
        reference, rated, _ = roles(config)
        by_item = {}
        for s in stimuli:
            if not s["mismatched"]:
                by_item.setdefault(s["item"], {})[s["condition"]] = s["id"]
        wanted = [reference] + rated
        items = sorted(item for item, ids in by_item.items() if all(c in ids for c in wanted))
        hidden = next(n for n in rated if config_role(config, n) == "hidden_reference")
        checksum = {s["id"]: s.get("checksum") for s in stimuli}
        for item in items:
            ref_sum, hidden_sum = checksum[by_item[item][reference]], checksum[by_item[item][hidden]]
            if ref_sum and ref_sum == hidden_sum:
                # The media's ETag is its checksum: identical bytes would point the rater at the hidden reference.
                raise ValueError(f"item {item!r}: the hidden reference ({hidden}) is byte-identical to the reference "
                                 f"({reference}); its ETag would give it away. Re-encode one of them "
                                 "(import_stimuli --transcode)")
        if not items:
            raise ValueError(f"no item has a stimulus in every condition of the page ({', '.join(wanted)})")
        k = int(config["items_per_rater"]) or len(items)
        if k < len(items):
            items = sorted(items[i] for i in rng.choice(len(items), k, replace=False))
        order = rng.permutation(len(items)) if config["order"] == "random" else range(len(items))

        def page(item):
            ids = by_item[item]
            shown = rng.permutation(len(rated))  # a fresh condition order on every page
            return TrialSpec(session=0, stimulus=ids[reference], stimuli=[ids[rated[j]] for j in shown])

        main = [page(items[i]) for i in order]
        practice = [page(items[int(i)]) for i in rng.integers(0, len(items), int(config["practice"]))]

        def no_check(*_):
            raise ValueError("MUSHRA pages have no instructed or repeated checks")

        return practice, main, no_check, no_check

    def media(self, trial):
        return ([trial.stimulus_id] if trial.stimulus_id else []) + list(trial.stimuli or [])

    def listening(self, trial):
        # mushra.js requires each rated stimulus heard for a second (or to its end) and logs "heard" then.
        from stimuli.models import Stimulus

        durations = dict(Stimulus.objects.filter(pk__in=list(trial.stimuli)).values_list("pk", "duration"))
        return [(LETTERS[i], max(0.0, min(1.0, durations.get(sid, 1.0) - 0.05)), "heard")
                for i, sid in enumerate(trial.stimuli)]

    def clean_answer(self, trial, payload, config):
        scores = payload.get("scores")
        expected = list(trial.stimuli)
        if not isinstance(scores, list) or len(scores) != len(expected):
            raise ValueError(f"scores: must be a list of {len(expected)} entries, one per stimulus on the page")
        out = []
        for i, (entry, stimulus) in enumerate(zip(scores, expected)):
            if not isinstance(entry, dict) or entry.get("stimulus") != stimulus:
                raise ValueError(f"scores[{i}]: must be {{stimulus, score, played}} for the page's stimulus {i + 1}")
            score = entry.get("score")
            if not is_number(score) or not 0 <= score <= 100 or not on_step(score, 0, 1):
                raise ValueError(f"scores[{i}].score: must be a whole number from 0 to 100 (the slider's steps)")
            if entry.get("played") is not True:
                raise ValueError(f"scores[{i}].played: every stimulus must be played before the page is submitted")
            out.append({"stimulus": stimulus, "score": score_value(score), "played": True})
        return {"scores": out}

    def trial_context(self, trial, config, urls):
        conditions = [{"label": LETTERS[i], "url": url, "index": i + 1, "stimulus": sid}
                      for i, (url, sid) in enumerate(zip(urls[1:], trial.stimuli))]
        reference = {"label": "R", "url": urls[0]}
        # "videos" holds the same dicts: the rater view gives each its media kind (audio or video player).
        return {"reference": reference, "conditions": conditions, "videos": [reference] + conditions,
                "layout": config["layout"], "question": config["question"], "bands": config["labels"],
                "trial_script": "studies/mushra.js"}

    def export_row(self, response, config):
        raise NotImplementedError("a MUSHRA page has one row per stimulus: export_rows")

    def export_rows(self, response, config, conditions):
        from stimuli.models import Stimulus

        trial = response.trial
        role = {c["name"]: c["role"] for c in conditions}
        entries = response.scores or [{"stimulus": s, "score": None, "played": False} for s in trial.stimuli]
        stimuli = Stimulus.objects.in_bulk([e["stimulus"] for e in entries])
        rows = []
        for position, entry in enumerate(entries):
            stimulus = stimuli[entry["stimulus"]]
            rows.append({
                "item": stimulus_item(stimulus), "condition": stimulus.condition, "role": role.get(stimulus.condition, ""),
                "stimulus": stimulus.id, "position": position, "reference": trial.stimulus_id,
                "score": entry["score"], "played": bool(entry["played"]),
            })
        return rows

    def analysis_options(self, config):
        return {"screening": dict(config["screening"])}


KIND = MushraKind()
