"""Reading and writing IEMOCAP's MOCAP_* text files.

Marker files (MOCAP_rotated, and MOCAP_hand when it holds the face markers) have two header rows:
``Frame# Time CH1 CH2 ... RHD`` (each marker named once), then the coordinate labels. The release
numbers them, ``X01 Y01 Z01 ... X53 Y53 Z53 X60 Y60 Z60 X61 Y61 Z61`` (the numbering skips 54-59);
plain ``X Y Z`` repeats are accepted too. The reader checks three labels per marker in X, Y, Z
order, sharing one number, and not what the numbers are. Head files (MOCAP_head) start with
``Frame# Time pitch roll yaw tra_x tra_y tra_z`` on the first or the second of two header lines;
the other header line is not checked.
Data rows are space separated: frame number (counted from the start of the dialog in the release,
so a sentence file may start at frame 755), time in seconds from the utterance's start (a little
above 0 in the release), then the values, ``NaN`` for a missing marker. The release's step is
0.0083418 s (119.88 fps); the reader accepts any step within 1 % of 1/120 s.

The parser is strict: a missing or unexpected header, a wrong column count, a non-numeric field,
non-increasing times or a frame rate far from 120 fps raise :class:`CorpusFormatError` naming the
file and line. One case is a counted skip instead: the file's last row, when the file ends
without a newline and the row has too few columns (a file cut short while copying), is dropped
with a :class:`TruncatedRowWarning`.
"""
import re
import warnings
from pathlib import Path

import numpy as np

from .base import MARKERS, MOCAP_FPS, CorpusFormatError, CorpusWarning

HEAD_FILE_COLUMNS = ("pitch", "roll", "yaw", "tra_x", "tra_y", "tra_z")
# The release numbers its 55 markers' coordinate labels 01-53, then 60 and 61 for the head markers.
RELEASE_LABEL_NUMBERS = tuple(range(1, 54)) + (60, 61)
RELEASE_STEP_S = 0.0083418
_FPS_TOLERANCE = 0.01
_LABEL_RE = re.compile(r"([XYZ])(\d*)", re.IGNORECASE)


class TruncatedRowWarning(CorpusWarning):
    """The last row of a MOCAP file was cut short and skipped."""


def read_marker_file(path, names=MARKERS):
    """Parse a marker file. Returns ``frames (T,) int, times (T,) s, xyz (T, len(names), 3)``, NaN where missing."""
    path = Path(path)
    lines, unterminated = _read_lines(path)
    _check_names(path, lines, list(names), "marker")
    if len(lines) < 2 or _is_numeric_row(lines[1]):
        raise CorpusFormatError(
            f"{path}:2: missing the coordinate-label header row (expected 'X01 Y01 Z01 ...' or 'X Y Z' "
            "for each marker)")
    check_coordinate_labels(path, lines[1].split(), list(names))
    columns = [f"{n}.{axis}" for n in names for axis in "xyz"]
    frames, times, values = _parse_rows(path, lines, 2, columns, unterminated)
    return frames, times, values.reshape(len(times), len(names), 3)


def check_coordinate_labels(path, labels, names):
    """Raise unless ``labels`` are three per marker, X, Y, Z in order, the three sharing one number (or none)."""
    if len(labels) != 3 * len(names):
        raise CorpusFormatError(
            f"{path}:2: expected {3 * len(names)} coordinate labels (X, Y, Z for each of {len(names)} markers), "
            f"found {len(labels)} starting {' '.join(labels[:6])!r}")
    for m, name in enumerate(names):
        triple = labels[3 * m:3 * m + 3]
        parsed = [_LABEL_RE.fullmatch(label) for label in triple]
        axes = "".join(match[1].upper() if match else "?" for match in parsed)
        numbers = {match[2] for match in parsed if match}
        if axes != "XYZ" or len(numbers) != 1:
            raise CorpusFormatError(
                f"{path}:2: coordinate labels {3 * m + 1}-{3 * m + 3} for marker {name} are {' '.join(triple)!r}; "
                "expected X, Y, Z sharing one number (e.g. 'X01 Y01 Z01') or plain 'X Y Z'")


def release_labels(names=MARKERS):
    """The release's numbered coordinate labels for ``names`` (``X01 Y01 Z01 ... X60 ... Z61`` for the 55 markers)."""
    numbers = RELEASE_LABEL_NUMBERS if list(names) == list(MARKERS) else range(1, len(names) + 1)
    return [f"{axis}{n:02d}" for n in numbers for axis in "XYZ"]


def read_head_file(path):
    """Parse a MOCAP_head file. Returns ``frames (T,), times (T,), head (T, 6)`` = pitch, roll, yaw (deg), tra_x/y/z."""
    path = Path(path)
    lines, unterminated = _read_lines(path)
    expected = ["Frame#", "Time", *HEAD_FILE_COLUMNS]
    # The release has two header lines; public descriptions disagree on which holds the column
    # names, so they may be on either, and the other (non-numeric) line is not checked.
    if len(lines) > 1 and lines[0].split() != expected and lines[1].split() == expected:
        return _parse_rows(path, lines, 2, list(HEAD_FILE_COLUMNS), unterminated)
    _check_names(path, lines, list(HEAD_FILE_COLUMNS), "head column")
    # (a blank second line is that other header line, not a blank line inside the data)
    first_data = 2 if len(lines) > 1 and not _is_numeric_row(lines[1]) else 1
    return _parse_rows(path, lines, first_data, list(HEAD_FILE_COLUMNS), unterminated)


def header_names(path):
    """The names in a MOCAP file's first header row, after ``Frame#`` and ``Time``."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        return fh.readline().split()[2:]


def write_marker_file(path, times, xyz, names=MARKERS, decimals=5, first_frame=1):
    """Write ``xyz (T, N, 3)`` at ``times (T,)`` in the release's marker-file format (numbered labels)."""
    xyz = np.asarray(xyz, dtype=float)
    header = "Frame# Time " + " ".join(names) + "\n" + " ".join(release_labels(names)) + "\n"
    _write_rows(path, header, times, xyz.reshape(len(xyz), -1), decimals, first_frame)


def write_head_file(path, times, head, decimals=5, first_frame=1):
    """Write ``head (T, 6)`` (pitch, roll, yaw in degrees, tra_x/y/z) in the MOCAP_head format."""
    header = "Frame# Time " + " ".join(HEAD_FILE_COLUMNS) + "\n"
    _write_rows(path, header, times, np.asarray(head, dtype=float), decimals, first_frame)


def _write_rows(path, header, times, values, decimals, first_frame):
    times = np.asarray(times, dtype=float)
    if len(times) != len(values):
        raise ValueError(f"{path}: {len(times)} times for {len(values)} rows")
    value_fmt = f"%.{decimals}f"
    rows = [
        f"{first_frame + i} {t:.5f} " + " ".join("NaN" if v != v else value_fmt % v for v in row)
        for i, (t, row) in enumerate(zip(times, values))
    ]
    Path(path).write_text(header + "\n".join(rows) + "\n", encoding="utf-8")


def _read_lines(path):
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CorpusFormatError(f"{path}: file is missing") from None
    except IsADirectoryError:
        raise CorpusFormatError(f"{path}: is a folder, not a file") from None
    if not raw:
        raise CorpusFormatError(f"{path}:1: missing header (the file is empty, 0 bytes)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CorpusFormatError(f"{path}: not a UTF-8/ASCII text file ({exc.reason} at byte {exc.start})") from None
    unterminated = not text.endswith("\n")
    return text.replace("\r\n", "\n").split("\n"), unterminated


def _is_numeric_row(line):
    first = line.split()[:1]
    if not first:
        return False
    try:
        float(first[0])
    except ValueError:
        return False
    return True


def _check_names(path, lines, expected, what):
    if not lines or not lines[0].strip():
        raise CorpusFormatError(f"{path}:1: missing header (the first line is empty)")
    if _is_numeric_row(lines[0]):
        raise CorpusFormatError(f"{path}:1: missing header: the first row is numeric, expected 'Frame# Time ...'")
    tokens = lines[0].split()
    if tokens[:2] != ["Frame#", "Time"]:
        raise CorpusFormatError(f"{path}:1: header should start with 'Frame# Time', found {' '.join(tokens[:2])!r}")
    found = tokens[2:]
    if found != expected:
        mismatch = next((i for i, (a, b) in enumerate(zip(found, expected)) if a != b), min(len(found), len(expected)))
        got = found[mismatch] if mismatch < len(found) else "<end of header>"
        want = expected[mismatch] if mismatch < len(expected) else "<end of header>"
        raise CorpusFormatError(
            f"{path}:1: unexpected {what} names: {len(found)} given, {len(expected)} expected; "
            f"name {mismatch + 1} is {got!r}, expected {want!r}")


def _parse_rows(path, lines, first, columns, unterminated):
    n_cols = 2 + len(columns)
    last = len(lines) - 1
    while last >= first and not lines[last].strip():
        last -= 1
    data = _fast_rows(lines, first, last, n_cols)
    if data is None:
        data = _checked_rows(path, lines, first, last, columns, unterminated)
    frames, times, rows = data[:, 0], data[:, 1], data[:, 2:]
    bad = np.flatnonzero(~np.isfinite(frames) | (frames != np.round(frames)))
    if bad.size:
        token = lines[first + bad[0]].split()[0]
        raise CorpusFormatError(f"{path}:{first + bad[0] + 1}: frame number {token!r} is not an integer")
    bad = np.flatnonzero(~np.isfinite(times))
    if bad.size:
        token = lines[first + bad[0]].split()[1]
        raise CorpusFormatError(f"{path}:{first + bad[0] + 1}: time {token!r} is not a finite number")
    _check_timing(path, times, first)
    return frames.astype(int), times, rows


def _fast_rows(lines, first, last, n_cols):
    """All rows at C speed when every row is well formed (single spaces, n_cols numbers); else None,
    and the row-by-row parser finds what is wrong."""
    if last < first:
        return None
    rows = lines[first:last + 1]
    if any(row.count(" ") != n_cols - 1 or row[:1] == " " for row in rows):
        return None
    try:
        values = np.loadtxt(rows, delimiter=" ", dtype=float, ndmin=2, comments=None)
    except ValueError:
        return None
    return values if values.shape == (len(rows), n_cols) else None


def _checked_rows(path, lines, first, last, columns, unterminated):
    """Row by row, for the exact file:line of whatever is wrong (and the truncated last row)."""
    n_cols = 2 + len(columns)
    rows = []
    for index in range(first, last + 1):
        tokens = lines[index].split()
        lineno = index + 1
        if not tokens:
            raise CorpusFormatError(f"{path}:{lineno}: blank line inside the data")
        if len(tokens) != n_cols:
            if index == last and unterminated and len(tokens) < n_cols:
                warnings.warn(
                    f"{path}:{lineno}: skipped 1 truncated final row ({len(tokens)} of {n_cols} columns, "
                    "no newline at end of file)", TruncatedRowWarning, stacklevel=4)
                continue
            raise CorpusFormatError(
                f"{path}:{lineno}: expected {n_cols} columns (Frame#, Time and {len(columns)} values), "
                f"found {len(tokens)}")
        try:
            rows.append(np.array(tokens, dtype=float))
        except ValueError:
            bad = next(i for i, tok in enumerate(tokens) if not _is_float(tok))
            name = ["Frame#", "Time"][bad] if bad < 2 else columns[bad - 2]
            raise CorpusFormatError(
                f"{path}:{lineno}: non-numeric value {tokens[bad]!r} in column {bad + 1} ({name})") from None
    if not rows:
        raise CorpusFormatError(f"{path}: no data rows after the header")
    return np.array(rows)


def _check_timing(path, times, first):
    steps = np.diff(times)
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0)) + 1
        raise CorpusFormatError(f"{path}:{first + bad + 1}: time {times[bad]:.5g} does not increase")
    if len(steps) and abs(np.median(steps) * MOCAP_FPS - 1) > _FPS_TOLERANCE:
        raise CorpusFormatError(
            f"{path}: median frame step {np.median(steps):.5f} s is not about 1/{MOCAP_FPS} s (the release's "
            f"step is {RELEASE_STEP_S} s); the reader expects {MOCAP_FPS} fps motion capture")


def _is_float(token):
    try:
        float(token)
    except ValueError:
        return False
    return True
