"""Reading an import manifest (CSV or JSON): one entry per stimulus file, each with its line number.

Plain Python, no Django. Required fields: ``file`` (relative paths resolve against the manifest's
folder), ``condition``, ``item``; every other field is kept as an attribute. Errors name the line and
the field, and all of them are reported at once.
"""
import csv
import io
import json
import math
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

REQUIRED = ("file", "condition", "item")
MAX_CONDITION = 64
MAX_ITEM = 120


class ManifestError(ValueError):
    """The manifest cannot be imported; ``problems`` lists every line and field at fault."""

    def __init__(self, path, problems):
        self.problems = list(problems)
        super().__init__(f"{path}: " + ("\n  ".join([""] + self.problems) if len(self.problems) > 1
                                        else self.problems[0]))


@dataclass(frozen=True)
class Entry:
    line: int
    path: Path
    condition: str
    item: str
    attributes: dict = field(default_factory=dict)

    @property
    def key(self) -> str:
        """The stimulus's natural key in its set: one stimulus per (item, condition)."""
        return json.dumps([self.item, self.condition], ensure_ascii=False)

    def where(self) -> str:
        return f"line {self.line} ({self.path.name})"


def read_manifest(path) -> list[Entry]:
    path = Path(path)
    return _entries(path, manifest_rows(path))


def manifest_rows(path) -> list:
    """The manifest's rows as read, before any check of their values: [(line, {column: value}, ...)]."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise ManifestError(path, ["no such file"]) from None
    except UnicodeDecodeError as error:
        raise ManifestError(path, [f"not UTF-8 text (byte {error.start})"]) from None
    except OSError as error:
        raise ManifestError(path, [error.strerror or str(error)]) from None
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return list(_csv_rows(path, text))
    if suffix == ".json":
        return list(_json_rows(path, text))
    raise ManifestError(path, [f"a manifest is a .csv or .json file, not {suffix or 'a file without extension'}"])


def _csv_rows(path, text):
    reader = csv.DictReader(io.StringIO(text, newline=""))
    try:
        header = reader.fieldnames
        if not header:
            raise ManifestError(path, ["line 1: the manifest is empty (it needs a header line: file,condition,item)"])
        names = [name.strip() for name in header]
        missing = [name for name in REQUIRED if name not in names]
        if missing:
            raise ManifestError(path, [f"line 1: the header lacks the column(s) {', '.join(missing)} "
                                       f"(it has {', '.join(names)})"])
        duplicated = sorted({name for name in names if names.count(name) > 1})
        if duplicated:
            raise ManifestError(path, [f"line 1: column(s) {', '.join(duplicated)} appear twice"])
        reader.fieldnames = names
        rows = []
        for row in reader:
            line = reader.line_num
            if None in row:
                rows.append((line, None, f"line {line}: {len(names) + len(row[None])} fields, the header has {len(names)}"))
                continue
            if all(not (value or "").strip() for value in row.values()):
                continue  # a blank line
            values = {k: (v or "").strip() for k, v in row.items()}
            rows.append((line, values, _bad_value(line, values)))
        return rows
    except csv.Error as error:
        # the reader counts a line once it has parsed it: the one it failed on is the next
        raise ManifestError(path, [f"line {reader.line_num + 1}: {error}"]) from None


def _json_rows(path, text):
    try:
        document = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as error:
        raise ManifestError(path, [f"line {error.lineno} column {error.colno}: {error.msg}"]) from None
    except ValueError as error:
        raise ManifestError(path, [str(error)]) from None
    except RecursionError:
        raise ManifestError(path, ["nested too deeply (a manifest's values are numbers, text, lists or objects "
                                   "a few levels deep)"]) from None
    listing = document.get("stimuli") if isinstance(document, dict) else document
    if not isinstance(listing, list):
        raise ManifestError(path, ['line 1: a JSON manifest is a list of objects, or an object with a "stimuli" list'])
    lines = _json_entry_lines(text, document)
    rows = []
    for index, entry in enumerate(listing):
        line = lines[index] if index < len(lines) else index + 1
        if not isinstance(entry, dict):
            rows.append((line, None, f"line {line}: entry {index + 1} is {type(entry).__name__}, not an object"))
            continue
        values, problem = {}, None
        for key, value in entry.items():
            if key in REQUIRED:
                if isinstance(value, bool) or not isinstance(value, (str, int)):
                    problem = f"line {line}, field {key}: must be a string, not {json.dumps(value)}"
                    break
                value = str(value).strip()
            values[key] = value
        problem = problem or _bad_value(line, values)
        rows.append((line, values if problem is None else None, problem))
    return rows


MAX_DEPTH = 20   # as a study file's values


def _bad_value(line, values) -> str | None:
    """Why one of a row's values cannot be stored as read, naming its line and field, or None: a NUL
    character (PostgreSQL's text and jsonb refuse it; SQLite would keep it silently), a number too large
    for a float (JSON's 1e400 reads as infinity, which no JSON column stores), nesting past MAX_DEPTH."""
    for name, value in values.items():
        stack = [(name, 0), (value, 0)]
        while stack:
            item, depth = stack.pop()
            if depth > MAX_DEPTH:
                return f"line {line}, field {name}: nested more than {MAX_DEPTH} levels"
            if isinstance(item, str) and "\x00" in item:
                return f"line {line}, field {name}: contains a NUL character"
            if isinstance(item, float) and not math.isfinite(item):
                return f"line {line}, field {name}: {item} is not a finite number (too large for a float)"
            if isinstance(item, dict):
                stack.extend((x, depth + 1) for pair in item.items() for x in pair)
            elif isinstance(item, list):
                stack.extend((x, depth + 1) for x in item)
    return None


def _no_constant(name):
    """NaN and Infinity are not JSON (RFC 8259) and no database stores them in a JSON column."""
    raise ValueError(f"{name} is not a JSON value; write null or a number")


def _json_entry_lines(text, document):
    """The line each entry of the stimulus list starts on (json gives no positions: scan for them)."""
    decoder = json.JSONDecoder()
    start = 0
    if isinstance(document, dict):
        start = text.find('"stimuli"')
        start = text.find(":", start) + 1
    pos = text.find("[", start) + 1
    lines = []
    while True:
        while pos < len(text) and text[pos] in " \t\r\n,":
            pos += 1
        if pos >= len(text) or text[pos] == "]":
            return lines
        try:
            _, end = decoder.raw_decode(text, pos)
        except json.JSONDecodeError:
            return lines
        lines.append(text.count("\n", 0, pos) + 1)
        pos = end


def _entries(path, rows):
    problems, entries, seen = [], [], {}
    folder = path.resolve().parent
    for line, values, problem in rows:
        if problem:
            problems.append(problem)
            continue
        missing = [name for name in REQUIRED if not values.get(name)]
        if missing:
            problems.extend(f"line {line}, field {name}: empty" for name in missing)
            continue
        invisible = [(name, ch) for name in ("condition", "item") for ch in values[name]
                     if unicodedata.category(ch) in ("Cc", "Cf")]
        if invisible:
            name, ch = invisible[0]
            # a zero-width space made a second condition that prints like the first
            problems.append(f"line {line}, field {name}: contains the invisible character U+{ord(ch):04X}")
            continue
        if len(values["condition"]) > MAX_CONDITION:
            problems.append(f"line {line}, field condition: longer than {MAX_CONDITION} characters")
            continue
        if len(values["item"]) > MAX_ITEM:
            problems.append(f"line {line}, field item: longer than {MAX_ITEM} characters")
            continue
        file_path = Path(values["file"]).expanduser()
        file_path = file_path if file_path.is_absolute() else folder / file_path
        if not file_path.is_file():
            problems.append(f"line {line}, field file: {file_path}: no such file")
            continue
        attributes = {k: v for k, v in values.items() if k not in REQUIRED}
        entry = Entry(line, file_path, values["condition"], values["item"], attributes)
        if entry.key in seen:
            problems.append(f"line {line}: item {entry.item!r} already has condition {entry.condition!r} "
                            f"(line {seen[entry.key]}); one file per item and condition")
            continue
        seen[entry.key] = line
        entries.append(entry)
    if problems:
        raise ManifestError(path, problems)
    if not entries:
        raise ManifestError(path, ["lists no stimuli"])
    return entries
