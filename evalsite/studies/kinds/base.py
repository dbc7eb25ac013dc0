"""What every study kind shares: the seeded rater lists, sessions, attention checks, and the plug-in contract.

A kind (``rating.py``, ``preference.py``, ...) is a ``StudyKind`` subclass instance named ``KIND`` in its
own module. It owns its part of the study-file schema (``options``), how a rater's list is drawn from the
seed (``main_trials`` and the check factories), how an answer is validated, its trial template and its
export columns. Everything else here (sessions, breaks, check placement, the rater seed) knows no kind.

Stimuli come in as dicts with ``id``, ``condition``, ``item``, ``speaker``, ``sentence`` and
``mismatched``. Every random draw comes from a ``numpy.random.Generator`` derived from the study seed
and the rater's index, so a rater's list can be rebuilt exactly from (study seed, rater index, config,
stimuli).
"""
from __future__ import annotations

import datetime
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np


class OptionError(ValueError):
    """A bad study option; ``key`` is its dotted study-file path (e.g. ``design.rating.scale.max``)."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key
        self.message = message


@dataclass(frozen=True)
class Option:
    """One study option: its config key, the study-file section holding it, default and checker.

    ``section`` is a dotted path under the study file's root (``design``, ``design.attention``,
    ``design.rating``, ``recruitment``); design sections are covered by the design hash.
    """

    key: str
    section: str
    default: Any
    check: Callable[[str, Any], Any]
    help: str = ""


def on_step(value: float, low: float, step: float) -> bool:
    """Whether value is low plus a whole number of steps, as a slider (<input type=range>) gives it: within
    a millionth of a step, which a decimal step's binary rounding (2.37 / 0.01 = 236.99999999999997)
    never reaches."""
    positions = (value - low) / step
    return abs(positions - round(positions)) <= 1e-6


def score_value(value) -> float:
    """A checked score as stored: a float, 0.0 for JSON's -0 and -0.0 (the sign means nothing on a scale and
    would show in replies and exports)."""
    return float(value) + 0.0


def is_number(value) -> bool:
    """A JSON number (not true/false) that is finite. Integers are finite whatever their size: they are
    never converted to float here, so a 400-digit integer is a number to compare, not an OverflowError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return isinstance(value, int) or math.isfinite(value)


# --- value checkers: each returns the normalised value or raises OptionError naming the key --------


# Counts in a design (stimuli or pages per rater, sentences, a quota): far above any study's, low enough
# that nothing computed from them (timedeltas, ranges, allocations) can overflow.
MAX_COUNT = 100_000
MINUTES_A_YEAR = 365 * 24 * 60


def _text_number(value) -> float | None:
    """The finite number a string holds (YAML kept it as text), else None."""
    if not isinstance(value, str):
        return None
    try:
        number = float(value)
    except ValueError:
        return None
    return number if math.isfinite(number) else None


def number_hint(value) -> str:
    """What to say when YAML kept a number as text. YAML 1.1 (PyYAML) reads an exponent form as a number
    only with a dot in the mantissa and a sign in the exponent: 1.0e-3 and 1.0e+5, not 1e-3 or 2.5e3."""
    if _text_number(value) is None:
        return ""
    mantissa, e, exponent = value.strip().replace("E", "e").partition("e")
    if not e:
        return " (it is in quotes, so YAML kept it as text)"
    if "." not in mantissa:
        mantissa += ".0"
    if exponent[:1] not in "+-":
        exponent = "+" + exponent
    return f" (YAML reads {value} as text: write {mantissa}e{exponent})"


def whole_number_hint(value) -> str:
    """number_hint for a whole number: 1e3 kept as text is written 1000."""
    number = _text_number(value)
    if number is not None and "e" in value.lower() and number.is_integer():
        return f" (YAML reads {value} as text: write {int(number)})"
    return number_hint(value)


def integer(low: int, high: int):
    """Bounded on both sides, always: an unbounded option reaches timedelta() or range() some day."""
    def check(key, value):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise OptionError(key, f"must be a whole number {low}..{high}, got {value!r}{whole_number_hint(value)}")
        return value
    return check


def number(low: float | None = None, high: float | None = None):
    def check(key, value):
        if not is_number(value):
            raise OptionError(key, f"must be a number, got {value!r}{number_hint(value)}")
        if (low is not None and value < low) or (high is not None and value > high):
            raise OptionError(key, f"must be in {low}..{high}, got {value!r}")
        try:
            return float(value)
        except OverflowError:
            raise OptionError(key, f"must be a number of at most 308 digits, got one of {len(str(value))}") from None
    return check


def boolean(key, value):
    if not isinstance(value, bool):
        raise OptionError(key, f"must be true or false, got {value!r}")
    return value


def text(max_length: int = 2000, allow_empty: bool = True):
    def check(key, value):
        if value is None and allow_empty:
            return ""
        if not isinstance(value, str) or len(value) > max_length or (not allow_empty and not value.strip()):
            raise OptionError(key, f"must be {'a non-empty' if not allow_empty else 'a'} text of at most {max_length} characters")
        return value
    return check


def yaml_hint(value) -> str:
    """What to say when YAML turned an unquoted text into another type (yes -> true, 3 -> 3, 2027-01-01 ->
    a date), so that the message names the fix instead of calling the value missing."""
    if isinstance(value, bool):
        return f" (YAML reads an unquoted {str(value).lower()}, yes, no, on or off as true/false: put it in quotes)"
    if isinstance(value, (int, float)):
        return f" (YAML read {value!r} as a number: put it in quotes)"
    if isinstance(value, (datetime.date, datetime.datetime)):
        return f" (YAML read {value.isoformat()} as a date: put it in quotes)"
    return ""


def shipped_languages() -> list[str]:
    """The languages this site has pages in (settings.LANGUAGES: English and every compiled catalog)."""
    from django.conf import settings

    return [code for code, _ in settings.LANGUAGES]


def localized_text(max_length: int = 2000, allow_empty: bool = True):
    """A text, or a ``{language: text}`` map (``{en: ..., de: ...}``); i18n.study_text picks the rater's.
    A map's languages must be ones the site ships: a text under any other key would never be shown."""
    plain = text(max_length, allow_empty)

    def check(key, value):
        if isinstance(value, dict):
            if not value:
                raise OptionError(key, "a {language: text} map needs at least one language")
            out = {}
            shipped = shipped_languages()
            for language, entry in value.items():
                if not isinstance(language, str) or not 2 <= len(language) <= 16:
                    raise OptionError(key, f"{language!r} is not a language code such as en, de or pt-br")
                if language.lower() not in shipped and language.lower().split("-")[0] not in shipped:
                    raise OptionError(f"{key}.{language}", f"this site has pages in {', '.join(shipped)} only; a "
                                                           f"text in {language!r} would never be shown")
                out[language] = plain(f"{key}.{language}", entry)
            return out
        if not isinstance(value, str) and value is not None:
            raise OptionError(key, f"must be a text or a {{language: text}} map, got {value!r}{yaml_hint(value)}")
        return plain(key, value)
    return check


def one_of(*choices: str):
    def check(key, value):
        if value not in choices:
            raise OptionError(key, f"must be one of {', '.join(choices)}, got {value!r}")
        return value
    return check


MAX_URL_CHARS = 2000   # what browsers and Prolific's own links stay well within


def url(key, value):
    if value in (None, ""):
        return ""
    if not isinstance(value, str) or not value.startswith(("https://", "http://")) or any(c.isspace() for c in value):
        raise OptionError(key, f"must be an http(s) URL, got {value!r:.80}")
    if len(value) > MAX_URL_CHARS:
        raise OptionError(key, f"must be a URL of at most {MAX_URL_CHARS} characters, got {len(value)}")
    return value


def name_list(key, value):
    """``all`` (stored as []) or a list of distinct non-empty names."""
    if value in ("all", None):
        return []
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise OptionError(key, "must be 'all' or a list of names")
    if len(set(value)) != len(value):
        raise OptionError(key, f"lists a name twice: {sorted({v for v in value if value.count(v) > 1})}")
    return list(value)


# low_anchor, mid_anchor: BS.1534-3's low- and mid-range anchors (the mid one is post-screened); anchor: any other
ROLES = ("", "reference", "hidden_reference", "anchor", "low_anchor", "mid_anchor")
CONDITION_KEYS = ("name", "display", "order", "role")


def condition_list(key, value):
    """The study's conditions in presentation order: ``{name, display, order, role}`` (COMMON contract)."""
    if value in (None, "all"):
        return []
    if not isinstance(value, list):
        raise OptionError(key, "must be a list of conditions (each a name, or a mapping with name/display/role)")
    out = []
    for i, entry in enumerate(value):
        where = f"{key}[{i}]"
        if isinstance(entry, str):
            entry = {"name": entry}
        if not isinstance(entry, dict):
            raise OptionError(where, f"must be a name or a mapping with name, display, role, got {entry!r}"
                                     f"{yaml_hint(entry)}")
        # "order" is what this check adds itself (the list position), so a checked list passes again.
        unknown = sorted(set(entry) - set(CONDITION_KEYS) - {"order"})
        if unknown:
            raise OptionError(f"{where}.{unknown[0]}", f"unknown condition field; known: {', '.join(CONDITION_KEYS)}")
        name = entry.get("name")
        if not isinstance(name, str) or not name.strip():
            raise OptionError(f"{where}.name", f"every condition needs a name{yaml_hint(name)}")
        display = entry.get("display") or name
        if not isinstance(display, str):
            raise OptionError(f"{where}.display", "must be a text")
        role = entry.get("role") or ""
        if role not in ROLES:
            raise OptionError(f"{where}.role", f"must be one of {', '.join(filter(None, ROLES))} (or empty), got {role!r}")
        order = entry.get("order", i)
        if isinstance(order, bool) or not isinstance(order, int):
            raise OptionError(f"{where}.order", f"must be a whole number, got {order!r}")
        out.append({"name": name, "display": display, "order": order, "role": role})
    # Listed order, unless explicit ``order`` numbers say otherwise; stored renumbered 0..n-1.
    out = [dict(c, order=i) for i, c in enumerate(sorted(out, key=lambda c: c["order"]))]
    names = [c["name"] for c in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise OptionError(key, f"lists condition(s) twice: {', '.join(twice)}")
    return out


def language_code(key, value):
    """"" (the rater's browser picks) or a language the site ships (settings.LANGUAGES)."""
    if value in (None, "", "auto"):
        return ""
    codes = shipped_languages()
    if value not in codes:
        raise OptionError(key, f"must be one of {', '.join(codes)} (or empty: the browser picks), got {value!r}")
    return value


def questionnaires(key, value):
    """The ``questionnaires`` option ({pre: [items], post: [items]}), checked by evalsite.studies.questionnaires."""
    from ..questionnaires import check_questionnaires

    try:
        check_questionnaires(value)
    except ValueError as error:
        where, _, message = str(error).partition(": ")
        if where.startswith("questionnaires") and message:
            raise OptionError(key + where[len("questionnaires"):], message) from None
        raise OptionError(key, str(error)) from None
    return value


# --- the options every kind has --------------------------------------------------------------------

COMMON_OPTIONS = [
    Option("conditions", "design", [], condition_list, "conditions in order; empty: all of the set's"),
    Option("items", "design", [], name_list, "items to use; 'all' or a list"),
    Option("sessions", "design", 2, integer(1, 20)),
    Option("min_break_minutes", "design", 0, number(0, 24 * 60), "least minutes between sessions"),
    Option("practice", "design", 1, integer(0, 50), "practice trials before session 1 (not analysed)"),
    Option("order", "design", "random", one_of("random", "fixed"), "random: shuffled per rater; fixed: item order"),
    Option("instructed_per_session", "design.attention", 1, integer(0, 50), "instructed-response checks per session"),
    Option("repeats", "design.attention", 1, integer(0, 50), "repeated trials (consistency checks)"),
    Option("end_on_attention_failures", "design.attention", 0, integer(0, 1000), "end after this many failed checks (0: never)"),
    Option("max_playback_failures", "design.attention", 3, integer(0, 1000),
           "'video does not play' this often screens the rater out (0: never)"),
    Option("too_fast", "design.attention", "flag", one_of("flag", "refuse"),
           "an answer sooner than the video(s) last: flag: stored marked too_fast; refuse: answered 400"),
    Option("timing_tolerance_ms", "design.attention", 300, integer(0, 60000),
           "how much sooner than the video(s) last an answer may come"),
    Option("questionnaires", "design", {}, questionnaires, "pages before (pre) and after (post) the trials"),
    Option("language", "texts", "", language_code, "language of the rater pages; empty: the browser's"),
    Option("quota", "recruitment", 0, integer(0, MAX_COUNT), "most raters holding a slot at once (0: no limit)"),
    Option("abandon_minutes", "recruitment", 120, integer(0, MINUTES_A_YEAR), "a silent rater frees the slot after this long"),
    Option("open_entry", "recruitment", False, boolean, "a bare link admits a new rater"),
    Option("completion_url", "recruitment", "", url, "where a finished rater is sent (with the code)"),
    # Checked together with the completion code by recruitment.check_recruitment.
    Option("platform", "recruitment", "", one_of("", "prolific"), "prolific: ids must have Prolific's format"),
    Option("screenout_code", "recruitment", "", text(64), "code for raters ended by the checks"),
    Option("screenout_url", "recruitment", "", url, "where a rater ended by the checks is sent"),
]


@dataclass
class TrialSpec:
    session: int
    stimulus: str | None = None
    left: str | None = None
    right: str | None = None
    attention_check: str = ""
    instructed_score: float | None = None
    instructed_side: str = ""
    repeat_of: int | None = None  # position in the same list
    stimuli: list[str] = field(default_factory=list)  # multi-stimulus pages: the rated stimuli in page order


def rater_seed(study_seed: int, rater_index: int) -> int:
    return int(np.random.SeedSequence([int(study_seed), int(rater_index)]).generate_state(1, np.uint64)[0] >> 1)


class StudyKind:
    """The plug-in contract. Subclasses set the class attributes and implement the trial hooks."""

    name: str = ""
    label: str = ""
    template: str = ""  # the trial page: a Jinja2 template under <app>/jinja2/ (evalsite/studies/jinja.py)
    options: list[Option] = []  # the kind's own options, in study-file order
    export_columns: list[str] = []
    media_fields: list[str] = []  # the Trial foreign keys a trial of this kind fills, in page order

    # --- options / study file ----------------------------------------------------------------

    def all_options(self) -> list[Option]:
        return COMMON_OPTIONS + self.options

    def defaults(self) -> dict:
        return {o.key: o.default for o in self.all_options()}

    def full_config(self, config: dict) -> dict:
        """The study's config with every default filled in and checked; unknown keys are refused by name."""
        if not isinstance(config, dict):
            raise ValueError(f"{self.name} study options must be a mapping")
        by_key = {o.key: o for o in self.all_options()}
        unknown = sorted(set(config) - set(by_key))
        if unknown:
            raise ValueError(f"unknown {self.name} study option(s): {', '.join(unknown)}")
        merged = {}
        for key, option in by_key.items():
            value = config.get(key, option.default)
            merged[key] = option.check(f"{option.section}.{key}", value)
        self.check_config(merged)
        return merged

    def check_config(self, config: dict) -> None:
        """Cross-option checks of a kind (e.g. scale min below max); raise OptionError."""

    # --- trial lists ----------------------------------------------------------------------------

    def build_trials(self, stimuli, config, study_seed, rater_index, coverage=None) -> list[TrialSpec]:
        """The rater's whole list, practice first (session 0), then sessions 1..n in presentation order."""
        config = self.full_config(config)
        rng = np.random.default_rng(rater_seed(study_seed, rater_index))
        practice, main, instructed, repeated = self.plan(stimuli, config, rng, study_seed, rater_index, coverage or {})
        return assemble(practice, main, config, rng, instructed, repeated)

    def plan(self, stimuli, config, rng, study_seed, rater_index, coverage):
        """(practice, main, instructed(session) -> TrialSpec, repeated(original) -> TrialSpec)."""
        raise NotImplementedError

    def media(self, trial) -> list[str]:
        """The stimulus ids a trial shows, in page order."""
        return [getattr(trial, field) for field in self.media_fields if getattr(trial, field)]

    def listening(self, trial) -> list[tuple[str, float, str]]:
        """What must have been watched before an answer to ``trial`` can honestly come (the too-fast check
        in answers.py): (the video's name in the page's log, seconds, rule) per video. Rule "ended": a
        ``play`` and a later ``ended`` at least that many seconds apart; "heard": the page's ``heard`` event.
        Default: every video of the page to its end, named as trial.js names them ("main" alone, else A, B)."""
        stimuli = [getattr(trial, field.removesuffix("_id")) for field in self.media_fields if getattr(trial, field)]
        labels = ["main"] if len(stimuli) == 1 else [chr(ord("A") + i) for i in range(len(stimuli))]
        return [(label, float(stimulus.duration), "ended") for label, stimulus in zip(labels, stimuli)]

    # --- answers --------------------------------------------------------------------------------

    def clean_answer(self, trial, payload: dict, config: dict) -> dict:
        """The kind's Response fields from a played trial's payload; raise ValueError naming the field."""
        raise NotImplementedError

    def attention_verdict(self, trial, fields: dict, first, config: dict) -> bool | None:
        """Passed/failed for a check trial; ``first`` is the original's Response for a repeat."""
        return None

    def trial_context(self, trial, config: dict, urls: list[str]) -> dict:
        """Template context for the trial page; ``urls`` are the media URLs of ``media(trial)``."""
        return {}

    def export_row(self, response, config: dict) -> dict:
        """The kind's columns of one answered trial."""
        raise NotImplementedError

    def export_rows(self, response, config: dict, conditions: list[dict]) -> list[dict]:
        """The kind's rows for one answered trial: one, unless a page rates several stimuli (MUSHRA)."""
        return [self.export_row(response, config)]

    def analysis_options(self, config: dict) -> dict:
        """Options the kind's analysis needs from the study (e.g. MUSHRA post-screening thresholds)."""
        return {}


def assemble(practice, main, config, rng, instructed, repeated):
    """Split into sessions, insert attention checks at random positions, number the repeats."""
    n_sessions = int(config["sessions"])
    if len(main) < n_sessions:
        raise ValueError(f"{len(main)} trial(s) cannot fill {n_sessions} sessions")
    sessions = [list(chunk) for chunk in np.array_split(np.array(main, dtype=object), n_sessions)]
    for s, trials in enumerate(sessions, start=1):
        for t in trials:
            t.session = s
    for s, trials in enumerate(sessions, start=1):
        for _ in range(int(config["instructed_per_session"])):
            check = instructed(s)
            check.session = s
            trials.insert(int(rng.integers(1, len(trials) + 1)), check)
    for _ in range(int(config["repeats"])):
        # The repeat goes into the next session (or later in the only one), never before its original.
        source = sessions[0]
        candidates = [t for t in source if not t.attention_check]
        if not candidates:
            break
        original = candidates[int(rng.integers(len(candidates)))]
        target = sessions[1] if n_sessions > 1 else source
        start = source.index(original) + 1 if target is source else 0
        check = repeated(original)
        check.session = 2 if n_sessions > 1 else 1
        check.repeat_of = original
        target.insert(int(rng.integers(start, len(target) + 1)), check)
    ordered = practice + [t for trials in sessions for t in trials]
    position = {id(t): i for i, t in enumerate(ordered)}
    for t in ordered:
        if t.repeat_of is not None:
            t.repeat_of = position[id(t.repeat_of)]
    return ordered
