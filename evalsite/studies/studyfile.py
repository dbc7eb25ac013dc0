"""The YAML study file: one file describes a whole study; this module loads, checks, writes and hashes it.

Layout (``study``, ``title``, ``kind`` and ``design.stimulus_set`` are required, every other key has a
default; docs/own-study.md has a complete example)::

    study: my-study                # the slug
    title: ...
    kind: rating                   # a module of evalsite/studies/kinds
    design:                        # everything the design hash covers
      stimulus_set: NAME
      seed: 1
      conditions: [...]            # {name, display, role}, in presentation order
      items: all                   # or a list of manifest items
      sessions: 2 ...              # the common trial options, questionnaires
      attention: {...}             # the attention checks
      rating: {...}                # the kind's own section (question, scale, ...)
    texts: {language, consent, instructions}   # Markdown; a text or {en: ..., de: ...}
    recruitment: {...}             # quota, entry, completion and screen-out codes/URLs

Each option is declared once, by the kind (``kinds.base.Option``): its config key, the section that
holds it, its default and its checker. Errors name the key and the line it is on.

The design hash is SHA-256 over the canonical JSON (sorted keys, no spaces, UTF-8) of
``{"kind": ..., "design": ...}`` with every default filled in, so two files that differ only in
texts, recruitment, comments or key order share it.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import yaml

from stimuli.names import SLUG_CHARS, set_name_problem

from .kinds import OptionError, get_kind, kind_names
from .kinds.base import condition_list, name_list, yaml_hint

TOP_KEYS = ("study", "title", "kind", "design", "texts", "recruitment")
TEXT_KEYS = ("consent", "instructions")
# Codes are what a rater gets at the end: dump_study writes them only when asked (--with-codes), so a
# study file can be shared or pre-registered without handing out the code that claims payment.
SECRET_KEYS = ("completion_code", "screenout_code")


# --- errors -----------------------------------------------------------------------------------------


@dataclass
class Problem:
    key: str
    line: int | None  # 1-based
    message: str

    def __str__(self):
        where = f"line {self.line}: " if self.line else ""
        return f"{where}{self.key}: {self.message}" if self.key else f"{where}{self.message}"


class StudyFileError(ValueError):
    """Everything wrong with a study file, each problem with its key and line."""

    def __init__(self, source: str, problems: list[Problem]):
        self.source = source
        self.problems = problems
        super().__init__("\n".join(f"{source}: {p}" for p in problems))


# --- reading YAML with line numbers ------------------------------------------------------------------


def parse(text: str, source: str = "study file") -> tuple[dict, dict[str, int]]:
    """The YAML mapping and, for every key path (``design.rating.scale.max``, ``design.conditions[0]``),
    the 1-based line of its value. Duplicate keys are refused, naming both lines."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except RecursionError:
        raise StudyFileError(source, [Problem("", None, "nested too deeply")]) from None
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        raise StudyFileError(source, [Problem("", mark.line + 1 if mark else None, f"not valid YAML: {error.problem}")]) from None
    except yaml.YAMLError as error:
        raise StudyFileError(source, [Problem("", None, f"not valid YAML: {error}")]) from None
    if node is None or not isinstance(node, yaml.MappingNode):
        raise StudyFileError(source, [Problem("", 1, "a study file is a YAML mapping (key: value lines)")])
    lines: dict[str, int] = {}
    problems: list[Problem] = []
    _walk(node, "", lines, problems, set(), 0)
    if problems:
        raise StudyFileError(source, problems)
    try:
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as error:  # e.g. a tag such as !!python/object
        mark = error.problem_mark or error.context_mark
        raise StudyFileError(source, [Problem("", mark.line + 1 if mark else None, f"not valid YAML: {error.problem}")]) from None
    return data, lines


MAX_DEPTH = 20


def _walk(node, path, lines, problems, seen_nodes, depth):
    # An alias makes the composer reuse a node: refusing them keeps "billion laughs" files out.
    if id(node) in seen_nodes:
        problems.append(Problem(path, node.start_mark.line + 1, "anchors and aliases (& and *) are not allowed"))
        return
    if depth > MAX_DEPTH:
        problems.append(Problem(path, node.start_mark.line + 1, f"nested more than {MAX_DEPTH} levels deep"))
        return
    if not isinstance(node, yaml.ScalarNode):
        seen_nodes.add(id(node))
    elif "\x00" in node.value:   # PostgreSQL's text and jsonb refuse it; SQLite would keep it silently
        problems.append(Problem(path, node.start_mark.line + 1, "contains a NUL character"))
        return
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag != "tag:yaml.org,2002:str":
                problems.append(Problem(path, key_node.start_mark.line + 1,
                                        f"keys must be plain names, not {getattr(key_node, 'value', '?')!r}"))
                continue
            key = key_node.value
            if "\x00" in key:
                problems.append(Problem(path, key_node.start_mark.line + 1, "a key contains a NUL character"))
                continue
            child = f"{path}.{key}" if path else key
            if key in seen:
                problems.append(Problem(child, key_node.start_mark.line + 1, f"given twice (first on line {seen[key]})"))
            seen[key] = key_node.start_mark.line + 1
            _walk(value_node, child, lines, problems, seen_nodes, depth + 1)
            lines[child] = key_node.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, f"{path}[{i}]", lines, problems, seen_nodes, depth + 1)


def line_of(lines: dict[str, int], key: str) -> int | None:
    """The line of ``key``, else of its nearest ancestor that the file has."""
    while key:
        if key in lines:
            return lines[key]
        cut = max(key.rfind("."), key.rfind("["))
        key = key[:cut] if cut > 0 else ""
    return None


# --- the parsed study --------------------------------------------------------------------------------


@dataclass
class Spec:
    """A validated study file: what a Study row holds."""

    slug: str
    title: str
    kind: str
    stimulus_set: str
    seed: int
    config: dict
    texts: dict = field(default_factory=dict)
    completion_code: str | None = None  # None: keep the study's (or a fresh random one)
    lines: dict = field(default_factory=dict, repr=False)

    @property
    def design_hash(self) -> str:
        return design_hash(self.kind, self.config, self.stimulus_set, self.seed)


def validate(data: dict, lines: dict[str, int], source: str = "study file") -> Spec:
    """Check every key of a parsed study file; StudyFileError lists all problems with their lines."""
    problems: list[Problem] = []

    def problem(key, message):
        problems.append(Problem(key, line_of(lines, key), message))

    for key in sorted(set(data) - set(TOP_KEYS)):
        problem(key, f"unknown key; a study file has {', '.join(TOP_KEYS)}")
    slug = data.get("study")
    if not isinstance(slug, str) or not slug or not set(slug) <= SLUG_CHARS or len(slug) > 50:
        problem("study", f"the study's slug is required: 1-50 lower-case letters, digits, '-' or '_'{yaml_hint(slug)}")
    title = data.get("title")
    if not isinstance(title, str) or not title.strip() or len(title) > 200:
        problem("title", f"a title of 1-200 characters is required{yaml_hint(title)}")
    kind_name = data.get("kind")
    try:
        kind = get_kind(kind_name) if isinstance(kind_name, str) else None
    except ValueError:
        kind = None
    if kind is None:
        problem("kind", f"must be one of {', '.join(kind_names())}, got {kind_name!r}")
        raise StudyFileError(source, problems)

    sections = {}
    for name in ("design", "texts", "recruitment"):
        value = data.get(name, {})
        if value is None:
            value = {}
        if not isinstance(value, dict):
            problem(name, "must be a mapping")
            value = {}
        sections[name] = value
    design = sections["design"]

    stimulus_set = design.get("stimulus_set")
    if not isinstance(stimulus_set, str) or not stimulus_set:
        problem("design.stimulus_set", "the name of the stimulus set (import_stimuli --set NAME) is required")
    elif set_problem := set_name_problem(stimulus_set):
        problem("design.stimulus_set", set_problem)
    seed = design.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        problem("design.seed", f"must be a whole number 0..2^63-1, got {seed!r}")
        seed = 0

    # Which keys may appear where: every option's section, plus the fixed keys.
    allowed: dict[str, set] = {"design": {"stimulus_set", "seed"}, "texts": set(TEXT_KEYS),
                               "recruitment": {"completion_code"}}
    for option in kind.all_options():
        parts = option.section.split(".")
        for depth in range(1, len(parts)):
            allowed.setdefault(".".join(parts[:depth]), set()).add(parts[depth])
        allowed.setdefault(option.section, set()).add(option.key)
    for section, keys in allowed.items():
        node = _get(data, section)
        if node is None:
            continue
        if not isinstance(node, dict):
            if section not in sections:
                problem(section, "must be a mapping")
            continue
        for key in sorted(set(node) - keys):
            # A section named after another kind (preference: in a rating study) is a likely slip.
            hint = f" (this study's kind is {kind.name})" if key in kind_names() else ""
            problem(f"{section}.{key}", f"unknown key{hint}; known here: {', '.join(sorted(keys))}")

    config = {}
    for option in kind.all_options():
        node = _get(data, option.section)
        if isinstance(node, dict) and option.key in node:
            value = node[option.key]
            if value == [] and option.check in (name_list, condition_list):
                # stored, [] means every one; written in a file it reads as "none", which is no study
                problem(f"{option.section}.{option.key}", f"an empty list selects no {option.key}: write 'all' "
                                                          f"(or leave the key out) to use every one, or list them")
                continue
        else:
            value = option.default
        try:
            config[option.key] = option.check(f"{option.section}.{option.key}", value)
        except OptionError as error:
            problem(error.key, error.message)
    if not problems:
        try:
            kind.check_config(config)
        except OptionError as error:
            problem(error.key, error.message)

    texts = _texts(sections["texts"], problem)
    recruitment = sections["recruitment"]
    code = recruitment.get("completion_code")
    if code is not None and (not isinstance(code, str) or not code or len(code) > 32
                             or not all(c.isalnum() or c in "-_" for c in code)):
        problem("recruitment.completion_code", "1-32 letters, digits, '-' or '_'")
        code = None
    if not problems:
        from .recruitment import check_recruitment

        try:
            check_recruitment(config, code or "")
        except ValueError as error:
            key, _, message = str(error).partition(": ")
            problem(f"recruitment.{key}", message or str(error))
    if problems:
        raise StudyFileError(source, problems)
    return Spec(slug=slug, title=title, kind=kind.name, stimulus_set=stimulus_set, seed=seed, config=config,
                texts=texts, completion_code=code, lines=lines)


def _get(data, dotted):
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return node


def _texts(section, problem) -> dict:
    """The Markdown texts: each a string or a ``{language: text}`` map."""
    from .kinds.base import localized_text

    check = localized_text(20000)
    out = {}
    for key in TEXT_KEYS:
        try:
            out[key] = check(f"texts.{key}", section.get(key, ""))
        except OptionError as error:
            problem(error.key, error.message)
    return out


def load_text(text: str, source: str = "study file") -> Spec:
    data, lines = parse(text, source)
    return validate(data, lines, source)


# --- hashing -----------------------------------------------------------------------------------------


def nest(kind: str, config: dict) -> dict:
    """The full config of ``kind`` arranged in its study-file sections, in the kind's option order."""
    out: dict = {}
    for option in get_kind(kind).all_options():
        node = out
        for part in option.section.split("."):
            node = node.setdefault(part, {})
        node[option.key] = config[option.key]
    return out


def design_part(kind: str, config: dict, stimulus_set: str, seed: int) -> dict:
    full = get_kind(kind).full_config(config)
    return {"stimulus_set": stimulus_set, "seed": int(seed), **nest(kind, full)["design"]}


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def design_hash(kind: str, config: dict, stimulus_set: str, seed: int) -> str:
    payload = {"kind": kind, "design": design_part(kind, config, stimulus_set, seed)}
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def study_design_hash(study) -> str:
    return design_hash(study.kind, study.config, study.stimulus_set.name, study.seed)


def file_hash(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


# --- writing -----------------------------------------------------------------------------------------


class _Flow(list):
    """A list written on one line: ``[a, b]``."""


class _FlowMap(dict):
    """A mapping written on one line: ``{name: a, display: A}``."""


class _Dumper(yaml.SafeDumper):
    pass


def _str(dumper, value):
    style = "|" if "\n" in value else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(str, _str)
_Dumper.add_representer(_Flow, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True))
_Dumper.add_representer(_FlowMap, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v.items(), flow_style=True))
_Dumper.add_representer(dict, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v.items(), flow_style=False))


def _scalar(value):
    return not isinstance(value, (dict, list))


def _styled(value):
    """Lists of scalars and condition-like entries on one line each; everything else in blocks."""
    if isinstance(value, dict):
        return {k: _styled(v) for k, v in value.items()}
    if isinstance(value, list):
        if all(_scalar(v) for v in value):
            return _Flow(value)
        out = []
        for v in value:
            if isinstance(v, list) and all(_scalar(x) for x in v):
                out.append(_Flow(v))
            elif isinstance(v, dict) and all(_scalar(x) for x in v.values()):
                out.append(_FlowMap(v))
            else:
                out.append(_styled(v))
        return out
    return value


def to_data(spec: Spec, with_codes: bool = False) -> dict:
    """The study file's content for ``spec``, every option written out, in the canonical key order."""
    nested = nest(spec.kind, spec.config)
    design = {"stimulus_set": spec.stimulus_set, "seed": spec.seed, **nested["design"]}
    design["conditions"] = [
        {"name": c["name"], "display": c["display"], **({"role": c["role"]} if c["role"] else {})}
        for c in spec.config["conditions"]
    ] or "all"
    design["items"] = spec.config["items"] or "all"
    texts = {**nested.get("texts", {})}
    for key in TEXT_KEYS:
        texts[key] = spec.texts.get(key, "")
    recruitment = dict(nested.get("recruitment", {}))
    if with_codes:
        if spec.completion_code:
            recruitment["completion_code"] = spec.completion_code
    else:
        for key in SECRET_KEYS:
            recruitment.pop(key, None)
    return {"study": spec.slug, "title": spec.title, "kind": spec.kind, "design": design, "texts": texts,
            "recruitment": recruitment}


def dump(spec: Spec, with_codes: bool = False) -> str:
    text = yaml.dump(_styled(to_data(spec, with_codes)), Dumper=_Dumper, sort_keys=False, allow_unicode=True,
                     width=10**6, default_flow_style=False)
    return text


def spec_of(study) -> Spec:
    """The Spec a Study row holds (for dump_study and the versions)."""
    return Spec(slug=study.slug, title=study.title, kind=study.kind, stimulus_set=study.stimulus_set.name,
                seed=int(study.seed), config=get_kind(study.kind).full_config(study.config),
                texts={k: (study.texts or {}).get(k, "") for k in TEXT_KEYS},
                completion_code=study.completion_code)


def dump_study(study, with_codes: bool = False, canonical: bool = False) -> str:
    """The study's file: the text last loaded when it still describes the study exactly (comments and
    layout kept, so load then dump gives the same bytes), else the canonical form of the database's state."""
    current = spec_of(study)
    last = None if canonical else study.file_versions.order_by("-number").first()
    if last is not None:
        try:
            loaded = load_text(last.text)
        except StudyFileError:
            loaded = None
        if loaded is not None and dump(loaded) == dump(current):
            file_codes = (loaded.completion_code, loaded.config["screenout_code"])
            if with_codes and file_codes == (current.completion_code, current.config["screenout_code"]):
                return last.text
            if not with_codes and file_codes == (None, ""):
                return last.text
    return dump(current, with_codes)


# --- texts for the rater pages -------------------------------------------------------------------------

ALLOWED_TAGS = {"p", "br", "hr", "em", "strong", "b", "i", "ul", "ol", "li", "a", "h2", "h3", "h4", "blockquote",
                "code", "pre", "table", "thead", "tbody", "tr", "th", "td"}


def render_markdown(text: str) -> str:
    """Markdown to HTML that is safe to show raters: any raw HTML is dropped or escaped (nh3/ammonia),
    links keep only http(s)/mailto and open with rel="noopener noreferrer"."""
    import markdown
    import nh3

    html = markdown.markdown(text or "", extensions=["tables"], output_format="html")
    return nh3.clean(html, tags=ALLOWED_TAGS, attributes={"a": {"href", "title"}},
                     url_schemes={"http", "https", "mailto"}, link_rel="noopener noreferrer")


def study_markdown(study, key: str) -> str:
    """A study's consent or instructions as safe HTML in the rater's language ("" when the file has none)."""
    from .i18n import study_text

    value = (study.texts or {}).get(key, "")
    if isinstance(value, str):
        return render_markdown(value) if value.strip() else ""
    return render_markdown(study_text(value))


# --- into the database ---------------------------------------------------------------------------------


def _flatten(value, path, out):
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(v, f"{path}.{k}", out)
    else:
        out[path] = value
    return out


def check_against_set(spec: Spec, source: str = "study file"):
    """Problems only the database can tell: the set exists, has the listed conditions and items, and a
    first rater's list can be built from it. Returns the StimulusSet."""
    from stimuli.models import StimulusSet

    from .assignment import stimulus_dicts
    from .models import Study

    def problem(key, message):
        return Problem(key, line_of(spec.lines, key), message)

    stimulus_set = StimulusSet.objects.filter(name=spec.stimulus_set).first()
    if stimulus_set is None:
        raise StudyFileError(source, [problem("design.stimulus_set", f"no stimulus set named {spec.stimulus_set!r}; "
                                              f"import it first: manage.py import_stimuli MANIFEST --set {spec.stimulus_set}")])
    problems = []
    present = set(stimulus_set.stimuli.values_list("condition", flat=True).distinct())
    for i, c in enumerate(spec.config["conditions"]):
        if c["name"] not in present:
            problems.append(problem(f"design.conditions[{i}]", f"condition {c['name']!r} is not in stimulus set "
                                    f"{stimulus_set.name} (it has {', '.join(sorted(present))})"))
    listed = {c["name"] for c in spec.config["conditions"]} or present
    for i, pair in enumerate(spec.config.get("pairs", [])):
        missing = [name for name in pair if name not in listed]
        if missing:
            problems.append(problem(f"design.{spec.kind}.pairs[{i}]",
                                    f"{', '.join(map(repr, missing))} not among the study's conditions"))
    if spec.config["items"]:
        probe = Study(kind=spec.kind, stimulus_set=stimulus_set, config={**spec.config, "items": []})
        items = {s["item"] for s in stimulus_dicts(probe)}
        for i, item in enumerate(spec.config["items"]):
            if item not in items:
                problems.append(problem(f"design.items[{i}]", f"item {item!r} has no stimulus in the study's conditions"))
    if not problems:
        study = Study(kind=spec.kind, stimulus_set=stimulus_set, config=spec.config, seed=spec.seed)
        try:
            get_kind(spec.kind).build_trials(stimulus_dicts(study), spec.config, spec.seed, 0)
        except ValueError as error:
            problems.append(problem("design", f"no trial list can be built from stimulus set {stimulus_set.name}: {error}"))
    if problems:
        raise StudyFileError(source, problems)
    return stimulus_set


def save(spec: Spec, text: str, source: str = "study file"):
    """Create or update the study from a validated file; returns (study, what happened).

    A study that has raters keeps its design: any design change is refused, naming the keys.
    Every file that changes anything is kept as a StudyFileVersion (text, design hash, time).
    """
    from django.db import transaction

    from .models import Study, StudyFileVersion

    stimulus_set = check_against_set(spec, source)
    with transaction.atomic():
        study = Study.objects.select_for_update().filter(slug=spec.slug).first()
        new_hash = spec.design_hash
        if study is not None:
            old_hash = study_design_hash(study)
            raters = study.raters.count()
            if raters and old_hash != new_hash:
                old = _flatten(design_part(study.kind, study.config, study.stimulus_set.name, study.seed), "design", {})
                new = _flatten(design_part(spec.kind, spec.config, spec.stimulus_set, spec.seed), "design", {})
                changed = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
                if study.kind != spec.kind:
                    changed.insert(0, "kind")
                raise StudyFileError(source, [
                    Problem(key, line_of(spec.lines, key),
                            f"study {spec.slug} has {raters} rater(s), so its design cannot change "
                            f"(was {old.get(key, study.kind)!r}); use a new slug for a new design")
                    for key in changed
                ])
            action = "updated" if old_hash != new_hash else "updated (design unchanged)"
        else:
            study, action = Study(slug=spec.slug), "created"
        before = (study.title, study.kind, study.stimulus_set_id, study.seed, study.config, study.texts,
                  study.completion_code)
        study.title, study.kind, study.stimulus_set, study.seed = spec.title, spec.kind, stimulus_set, spec.seed
        study.config = spec.config
        study.texts = {key: spec.texts.get(key, "") for key in TEXT_KEYS}
        if spec.completion_code:
            study.completion_code = spec.completion_code
        after = (study.title, study.kind, study.stimulus_set_id, study.seed, study.config, study.texts,
                 study.completion_code)
        if action != "created" and before == after:
            action = "unchanged"
        study.save()
        last = study.file_versions.order_by("-number").first()
        if last is None or last.file_hash != file_hash(text):
            StudyFileVersion.objects.create(study=study, number=(last.number + 1) if last else 1, text=text,
                                            design_hash=new_hash, file_hash=file_hash(text))
    return study, action
