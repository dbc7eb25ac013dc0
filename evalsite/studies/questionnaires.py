"""Questionnaire pages before and after the trials: item definitions, validation, forms and screening.

A study's ``questionnaires`` option maps ``pre`` and/or ``post`` to a list of items. An item is a dict:
``id``, ``type`` (single, multiple, likert, number, text), ``text``, ``required`` (default true) and, by
type, ``options`` (single, multiple), ``points``/``labels`` (likert), ``min``/``max``/``integer``
(number), ``max_length`` (text), and ``screen_out`` (answers that end the study, single/multiple).
Texts and option labels are a string or a ``{language: text}`` map. ``{"block": "demographics"}``
stands for the ready-made items of DEMOGRAPHICS (age band, gender, native language, hearing, vision,
device), whose texts are translated by the site's catalog.
"""
import re

from django import forms
from django.utils.functional import Promise
from django.utils.translation import gettext_lazy as _

from .i18n import study_text as localized

# The largest number a questionnaire number item accepts (or names as its min/max) either way.
NUMBER_BOUND = 10 ** 15

PHASES = ("pre", "post")
TYPES = ("single", "multiple", "likert", "number", "text")
ITEM_KEYS = {"id", "type", "text", "required", "options", "points", "labels", "min", "max", "integer",
             "max_length", "screen_out", "help"}
ITEM_ID = re.compile(r"[a-z][a-z0-9_]{0,39}")
DEFAULT_LIKERT_LABELS = {5: [_("Strongly disagree"), _("Disagree"), _("Neither agree nor disagree"), _("Agree"),
                             _("Strongly agree")]}


def _choices(*pairs):
    return [{"value": value, "label": label} for value, label in pairs]


DEMOGRAPHICS = [
    {"id": "age_band", "type": "single", "text": _("How old are you?"), "options": _choices(
        ("18-24", "18\u201324"), ("25-34", "25\u201334"), ("35-44", "35\u201344"), ("45-54", "45\u201354"),
        ("55-64", "55\u201364"), ("65+", _("65 or older")), ("no_answer", _("Prefer not to say")))},
    {"id": "gender", "type": "single", "text": _("What is your gender?"), "options": _choices(
        ("female", _("Female")), ("male", _("Male")), ("diverse", _("Non-binary or another gender")),
        ("no_answer", _("Prefer not to say")))},
    {"id": "native_language", "type": "text", "text": _("What is your native language (or languages)?"),
     "max_length": 200},
    {"id": "hearing", "type": "single", "text": _("Do you have a hearing impairment?"), "options": _choices(
        ("no", _("No")), ("yes", _("Yes")), ("no_answer", _("Prefer not to say")))},
    {"id": "vision", "type": "single",
     "text": _("Do you have normal or corrected-to-normal vision (glasses or contact lenses are fine)?"),
     "options": _choices(("yes", _("Yes")), ("no", _("No")), ("no_answer", _("Prefer not to say")))},
    {"id": "device", "type": "multiple", "text": _("What are you using for this study? Choose all that apply."),
     "options": _choices(("desktop", _("Desktop or laptop computer")), ("tablet", _("Tablet")),
                         ("phone", _("Phone")), ("headphones", _("Headphones")),
                         ("speakers", _("Loudspeakers")))},
]
BLOCKS = {"demographics": DEMOGRAPHICS}


def english(value):
    """The text as exports carry it: English where given (lazy texts resolved in English)."""
    from django.utils import translation

    with translation.override("en"):
        return localized(value, "en")


def _text_ok(value):
    return isinstance(value, str) and value.strip() or (
        isinstance(value, dict) and value and all(isinstance(k, str) and isinstance(v, str) and v.strip()
                                                  for k, v in value.items())
    ) or isinstance(value, Promise)  # a lazy translation from a ready-made block


def expand(items, where):
    """The item list with blocks replaced by their items; ValueError naming the entry for a bad block."""
    out = []
    for i, item in enumerate(items):
        if isinstance(item, dict) and "block" in item:
            name = item["block"]
            if set(item) != {"block"} or name not in BLOCKS:
                raise ValueError(f"{where}[{i}].block: must be one of {', '.join(sorted(BLOCKS))}, alone")
            out.extend(dict(b) for b in BLOCKS[name])
        else:
            out.append(item)
    return out


def _option_values(item):
    return [str(o["value"]) if isinstance(o, dict) else str(o) for o in item.get("options", [])]


def check_item(item, where):
    if not isinstance(item, dict):
        raise ValueError(f"{where}: must be a mapping with id, type and text")
    unknown = sorted(set(item) - ITEM_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}")
    if not isinstance(item.get("id"), str) or not ITEM_ID.fullmatch(item["id"]):
        raise ValueError(f"{where}.id: lower-case letters, digits and _, starting with a letter (at most 40)")
    kind = item.get("type")
    if kind not in TYPES:
        raise ValueError(f"{where}.type: must be one of {', '.join(TYPES)}")
    if not _text_ok(item.get("text")):
        raise ValueError(f"{where}.text: a non-empty text, or a map of language to text")
    if not isinstance(item.get("required", True), bool):
        raise ValueError(f"{where}.required: true or false")
    if kind in ("single", "multiple"):
        options = item.get("options")
        if not isinstance(options, list) or len(options) < 2:
            raise ValueError(f"{where}.options: a list of at least two options")
        for j, option in enumerate(options):
            label = option.get("label") if isinstance(option, dict) else option
            if isinstance(option, dict) and (set(option) - {"value", "label"} or "value" not in option):
                raise ValueError(f"{where}.options[{j}]: a text, or a mapping with value and label")
            if not (isinstance(option, (str, int, float)) or _text_ok(label)):
                raise ValueError(f"{where}.options[{j}]: a text, or a mapping with value and label")
        values = _option_values(item)
        if len(set(values)) != len(values):
            raise ValueError(f"{where}.options: two options have the same value")
        if any(";" in v for v in values):
            raise ValueError(f"{where}.options: values must not contain ';' (multiple answers are joined with it)")
        screen = item.get("screen_out", [])
        if not isinstance(screen, list) or any(str(v) not in values for v in screen):
            raise ValueError(f"{where}.screen_out: a list of this item's option values")
    elif "screen_out" in item:
        raise ValueError(f"{where}.screen_out: only for single and multiple choice")
    if kind == "likert":
        points = item.get("points", 5)
        if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= 11:
            raise ValueError(f"{where}.points: a whole number from 2 to 11")
        labels = item.get("labels")
        if labels is None and points not in DEFAULT_LIKERT_LABELS:
            raise ValueError(f"{where}.labels: give {points} labels (defaults exist for 5 points only)")
        if labels is not None and (not isinstance(labels, list) or len(labels) != points
                                   or not all(_text_ok(label) for label in labels)):
            raise ValueError(f"{where}.labels: a list of {points} texts, one per point")
    if kind == "number":
        for bound in ("min", "max"):
            value = item.get(bound)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                      or not abs(value) <= NUMBER_BOUND):  # also refuses NaN and infinities
                raise ValueError(f"{where}.{bound}: a number from -{NUMBER_BOUND} to {NUMBER_BOUND}")
        if item.get("min") is not None and item.get("max") is not None and item["min"] > item["max"]:
            raise ValueError(f"{where}.min: must not exceed max")
    if kind == "text":
        length = item.get("max_length", 2000)
        if isinstance(length, bool) or not isinstance(length, int) or not 1 <= length <= 10000:
            raise ValueError(f"{where}.max_length: a whole number from 1 to 10000")


def check_questionnaires(value):
    """The expanded {phase: [items]} of a study's ``questionnaires`` option, or ValueError naming the key."""
    if not isinstance(value, dict):
        raise ValueError("questionnaires: a mapping with pre and/or post")
    unknown = sorted(set(value) - set(PHASES))
    if unknown:
        raise ValueError(f"questionnaires: unknown part(s) {', '.join(unknown)} (pre, post)")
    out = {}
    for phase in PHASES:
        items = value.get(phase, [])
        where = f"questionnaires.{phase}"
        if not isinstance(items, list):
            raise ValueError(f"{where}: a list of items")
        items = expand(items, where)
        seen = set()
        for i, item in enumerate(items):
            check_item(item, f"{where}[{i}]")
            if item["id"] in seen:
                raise ValueError(f"{where}[{i}].id: {item['id']!r} is used twice")
            seen.add(item["id"])
        if items:
            out[phase] = items
    return out


def items_for(config, phase):
    return check_questionnaires(config.get("questionnaires") or {}).get(phase, [])


def finished_state(config, now):
    """(state, finished_at) after the last trial: the questionnaire after the trials if there is one, else done."""
    from .models import DONE, POST_QUESTIONS

    return (POST_QUESTIONS, None) if items_for(config, "post") else (DONE, now)


def _option_pairs(item, language):
    pairs = []
    for option in item["options"]:
        if isinstance(option, dict):
            pairs.append((str(option["value"]), localized(option.get("label", option["value"]), language)))
        else:
            pairs.append((str(option), str(option)))
    return pairs


def likert_labels(item):
    return item.get("labels") or DEFAULT_LIKERT_LABELS[item.get("points", 5)]


def build_form(items, data=None, language=None):
    """A Django form with one field per item, named after the item id (native inputs: keyboard-ready)."""
    fields = {}
    for item in items:
        common = {"label": localized(item["text"], language), "required": item.get("required", True),
                  "help_text": localized(item.get("help", ""), language)}
        kind = item["type"]
        if kind == "single":
            field = forms.ChoiceField(choices=_option_pairs(item, language), widget=forms.RadioSelect, **common)
        elif kind == "multiple":
            field = forms.MultipleChoiceField(choices=_option_pairs(item, language),
                                              widget=forms.CheckboxSelectMultiple, **common)
        elif kind == "likert":
            labels = [localized(label, language) for label in likert_labels(item)]
            choices = [(str(k + 1), label) for k, label in enumerate(labels)]
            field = forms.TypedChoiceField(choices=choices, coerce=int, widget=forms.RadioSelect(
                attrs={"class": "likert"}), **common)
        elif kind == "number":
            cls = forms.IntegerField if item.get("integer") else forms.FloatField
            # Bounded even when the item sets none, so every accepted answer is a float the database can store
            # (a 400-digit integer is a clear form error, not an OverflowError).
            bound = NUMBER_BOUND
            field = cls(min_value=item["min"] if item.get("min") is not None else -bound,
                        max_value=item["max"] if item.get("max") is not None else bound, **common)
            field.widget.attrs["inputmode"] = "numeric" if item.get("integer") else "decimal"
        else:
            field = forms.CharField(max_length=item.get("max_length", 2000), widget=forms.Textarea(
                attrs={"rows": 2}) if item.get("max_length", 2000) > 200 else forms.TextInput, **common)
        fields[item["id"]] = field
    single = [item["id"] for item in items if item["type"] != "multiple"]
    form_class = type("QuestionnaireForm", (forms.Form,), {**fields, "clean": _one_value_each(single)})
    return form_class(data=data, auto_id="q-%s")


def _one_value_each(names):
    """A form's clean(): an item that takes one answer refuses a post that sends several (gender=female&
    gender=male), which Django's form would silently read as the last one."""
    def clean(self):
        for name in names:
            if hasattr(self.data, "getlist") and len(self.data.getlist(name)) > 1:
                self.add_error(name, _("Give one answer here."))
        return self.cleaned_data
    return clean


def answer_rows(items, cleaned):
    """(question id, answer text, numeric value or None) per item, in the form's order; empty optional ones too."""
    rows = []
    for item in items:
        value = cleaned.get(item["id"])
        number = None
        if item["type"] == "multiple":
            chosen = set(value or [])
            text = ";".join(v for v in _option_values(item) if v in chosen)  # in the item's order
        elif item["type"] == "likert":
            number = float(value) if value not in (None, "") else None
            text = english(likert_labels(item)[int(value) - 1]) if number is not None else ""
        elif item["type"] == "number":
            number = float(value) if value is not None else None
            text = "" if value is None else (str(int(value)) if item.get("integer") else repr(float(value)))
        else:
            text = "" if value is None else str(value).strip()
        rows.append((item["id"], text, number))
    return rows


def screens_out(items, rows):
    """The first item whose answer is listed in its ``screen_out``, or None."""
    by_id = {item["id"]: item for item in items}
    for question, text, _value in rows:
        screen = {str(v) for v in by_id[question].get("screen_out", [])}
        if screen and screen & set(text.split(";")):
            return question
    return None
