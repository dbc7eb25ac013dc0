"""``python -m synthesis corpus check``: validate a whole corpus before anything is built.

Every file the features are computed from is read and checked the way ``features build`` would
use it, without computing features: the label and transcription files (when the corpus opens),
each utterance's wav header, and for the marker wearer's turns MOCAP_rotated and MOCAP_head (and
MOCAP_hand when it holds raw face markers), their frame counts, the audio/motion alignment and the
marker gaps that make ``features build`` skip an utterance. Per speaker, markers missing from all
of the neutral material are reported once. Each problem carries its file (and line where there is
one) and what is skipped because of it.

It lives with the features because it predicts what the feature code will skip (gap limits, the
markers behind the eyebrow and head streams); the reading itself is the corpus reader's.
"""
import sys
import warnings
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from ..corpus import CorpusFormatError, open_corpus
from ..corpus.base import MARKERS, CorpusWarning
from ..corpus.iemocap import RELEASE_SAMPLE_RATE, Problem, common_length, read_wav_info
from ..parallel import run_tasks
from .gaps import MotionGapError, fill_gaps, require_markers
from .headpose import RIGID_MARKERS

BROW_MARKERS = tuple(f"{side}BRO{i}" for side in "LR" for i in range(1, 5))
_OPEN: dict = {}


@dataclass
class UtteranceCheck:
    """What ``check_utterance`` found: ``usable`` means features build would produce streams."""

    id: str
    problems: list = field(default_factory=list)
    usable: bool = True
    audio_ok: bool = True
    present: tuple = ()       # markers present somewhere in MOCAP_rotated (wearer's turns only)


@dataclass
class CheckReport:
    label: str
    root: str
    sessions: dict            # session -> {"dialogs", "utterances", "with_motion", "usable", "emotions"}
    problems: list
    usable: int               # utterances with motion that features build would use
    with_motion: int

    @property
    def errors(self):
        return [p for p in self.problems if p.severity == "error"]

    @property
    def ok(self):
        """The corpus is usable: it opens, and every speaker with motion has usable utterances."""
        return self.usable > 0 and not any(p.severity == "fatal" for p in self.problems)


def _corpus(root):
    if root not in _OPEN:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CorpusWarning)     # reported once, by the parent
            _OPEN[root] = open_corpus(root)
    return _OPEN[root]


def check_utterance(root, utt_id):
    """Check one utterance's files; returns an :class:`UtteranceCheck`."""
    corpus = _corpus(root)
    utt = corpus.utterance(utt_id)
    result = UtteranceCheck(utt_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CorpusWarning)
        try:
            _check(corpus, utt, result)
        except MotionGapError as exc:
            _add(result, "error", str(exc), f"utterance {utt.id} (features build skips it)")
        except CorpusFormatError as exc:
            _add(result, "error", str(exc), f"utterance {utt.id}")
    for w in caught:
        if issubclass(w.category, CorpusWarning):
            _add(result, "warning", str(w.message), "", usable=True)
    return result


def _add(result, severity, message, skipped, usable=False):
    path, line, text = _split_location(message)
    result.problems.append(Problem(severity, path, line, text, skipped))
    result.usable = result.usable and usable


def _split_location(message):
    """``"path:12: text"`` -> (path, 12, text); ``"path: text"`` -> (path, 0, text)."""
    head, sep, rest = message.partition(": ")
    if not sep:
        return "", 0, message
    path, colon, line = head.rpartition(":")
    if colon and line.isdigit():
        return path, int(line), rest
    return head, 0, rest


def _check(corpus, utt, result):
    try:
        info = read_wav_info(utt.wav_path)
    except CorpusFormatError:
        result.audio_ok = False
        raise
    if info.sample_rate != RELEASE_SAMPLE_RATE:
        _add(result, "warning", f"{utt.wav_path}: sampled at {info.sample_rate} Hz, not the release's "
             f"{RELEASE_SAMPLE_RATE}; features build resamples it to {RELEASE_SAMPLE_RATE} Hz", "", usable=True)
    if not utt.has_motion:
        return
    missing = [p for p in corpus.source_files(utt) if not p.exists()]
    if missing:
        raise CorpusFormatError(f"{missing[0]}: file is missing" + (
            f" (and {len(missing) - 1} more of the utterance's files)" if len(missing) > 1 else ""))
    rotated_path = corpus.motion_path(utt, "MOCAP_rotated")
    times, rotated = corpus.markers(utt)
    result.present = tuple(np.isfinite(rotated).all(axis=2).any(axis=0))
    lengths = {rotated_path: len(rotated)}
    if corpus.has_raw_face_markers(utt):
        raw_path = corpus.motion_path(utt, "MOCAP_hand")
        raw = fill_gaps(corpus.raw_markers(utt)[1])
        lengths[raw_path] = len(raw)
    else:
        head_path = corpus.motion_path(utt, "MOCAP_head")
        angles = fill_gaps(np.asarray(corpus.head(utt))[:, None, :3])[:, 0]
        if not np.isfinite(angles).all():
            raise CorpusFormatError(f"{head_path}: head angles missing for more than the gap limit")
        lengths[head_path] = len(angles)
    n = common_length(utt.id, lengths)
    step = float(np.median(np.diff(times[:n]))) if n > 1 else None
    corpus.check_alignment(utt, n, step, times)
    filled = fill_gaps(rotated[:n])
    require_markers(filled, BROW_MARKERS, rotated_path, "eyebrow stream")
    if corpus.has_raw_face_markers(utt):
        require_markers(raw[:n], RIGID_MARKERS, raw_path, "head pose")
    absent = [MARKERS[i] for i, here in enumerate(result.present) if not here]
    if absent:
        _add(result, "warning", f"{rotated_path}: marker(s) {', '.join(absent)} missing throughout",
             "the FAPs that use them, for this utterance", usable=True)



def check_corpus(root, jobs=1, dask=None, progress=None):
    """Check every utterance under ``root``; returns a :class:`CheckReport`.

    ``progress(done, total)`` is called as utterances finish (the CLI draws its bar with it).
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CorpusWarning)      # corpus.problems holds them
            corpus = open_corpus(root)
    except CorpusFormatError as exc:
        path, line, text = _split_location(str(exc))
        return CheckReport("corpus", str(root), {}, [Problem("fatal", path, line, text, "the whole corpus")], 0, 0)
    problems = list(corpus.problems)
    everything = corpus.utterances(with_motion=False)
    tasks = [(str(corpus.root), u.id) for u in everything]
    finished = []

    def tick(index, result):
        finished.append(index)
        if progress:
            progress(len(finished), len(tasks))

    results = run_tasks(check_utterance, tasks, jobs=jobs, dask=dask, on_result=tick)
    by_id = {r.id: r for r in results}
    for r in results:
        problems += r.problems
    problems += _neutral_problems(corpus, everything, by_id)
    sessions = {}
    usable = with_motion = 0
    for u in everything:
        row = sessions.setdefault(u.session, {"dialogs": set(), "utterances": 0, "with_motion": 0, "usable": 0,
                                              "emotions": Counter()})
        row["dialogs"].add(u.dialog)
        row["utterances"] += 1
        row["emotions"][u.emotion] += 1
        if u.has_motion:
            row["with_motion"] += 1
            with_motion += 1
            if by_id[u.id].usable:
                row["usable"] += 1
                usable += 1
    for row in sessions.values():
        row["dialogs"] = len(row["dialogs"])
    for speaker in sorted({u.speaker for u in everything if u.has_motion}):
        if not any(by_id[u.id].usable for u in everything if u.speaker == speaker and u.has_motion):
            problems.append(Problem("error", speaker, 0, "no usable utterance with motion",
                                    f"speaker {speaker} (nothing of it can be built)"))
    return CheckReport(corpus.label, str(corpus.root), dict(sorted(sessions.items())), problems, usable, with_motion)


def _neutral_problems(corpus, everything, by_id):
    """Per speaker, once: no neutral utterance, or markers missing from all neutral material."""
    problems = []
    speakers = sorted({u.speaker for u in everything if u.has_motion})
    for speaker in speakers:
        own = [u for u in everything if u.speaker == speaker and u.has_motion and by_id[u.id].present]
        neutral = [u for u in own if u.emotion == "neu"]
        if not neutral:
            problems.append(Problem("warning", speaker, 0, "no readable neutral utterance with motion; the neutral "
                                    "face comes from its first utterances of any emotion", ""))
            continue
        present = np.any([by_id[u.id].present for u in neutral], axis=0)
        absent = [MARKERS[i] for i in np.flatnonzero(~present)]
        if absent:
            skipped = "the FAPs that use them for every utterance of the speaker"
            if set(absent) & set(BROW_MARKERS):
                skipped = f"every utterance of {speaker} (the eyebrow stream needs them)"
            problems.append(Problem("warning", speaker, 0, f"marker(s) {', '.join(absent)} missing from all "
                                    f"{len(neutral)} neutral utterance(s)", skipped))
    return problems


def format_report(report):
    """The report as text: per-session counts, every problem, the verdict."""
    lines = [f"{report.label} at {report.root}"]
    if report.sessions:
        lines.append(f"{'session':>7}  {'dialogs':>7}  {'utterances':>10}  {'with motion':>11}  {'usable':>6}  emotions")
        for session, row in report.sessions.items():
            emotions = " ".join(f"{k} {v}" for k, v in sorted(row["emotions"].items(), key=lambda kv: (-kv[1], kv[0])))
            lines.append(f"{session:>7}  {row['dialogs']:>7}  {row['utterances']:>10}  {row['with_motion']:>11}  "
                         f"{row['usable']:>6}  {emotions}")
    counts = Counter(p.severity for p in report.problems)
    lines.append(f"problems: {counts.get('fatal', 0) + counts.get('error', 0)} error(s), "
                 f"{counts.get('warning', 0)} warning(s)")
    order = {"fatal": 0, "error": 1, "warning": 2}
    for problem in sorted(report.problems, key=lambda p: (order[p.severity], p.path, p.line)):
        lines.append(f"  {problem}")
    verdict = "usable" if report.ok else "NOT usable"
    lines.append(f"{verdict}: {report.usable} of {report.with_motion} utterances with motion pass "
                 f"({report.with_motion - report.usable} skipped)")
    return "\n".join(lines)


class Progress:
    """A tqdm bar on a terminal; elsewhere (logs, CI) one line each time another tenth of the work is done."""

    def __init__(self, desc, stream=None, steps=10):
        self.desc, self.stream, self.steps = desc, stream or sys.stderr, steps
        self.bar = None
        self.printed = 0
        if self.stream.isatty():
            from tqdm.auto import tqdm

            self.bar = tqdm(desc=desc, file=self.stream)

    def __call__(self, done, total):
        if self.bar is not None:
            self.bar.total = total
            self.bar.update(done - self.bar.n)
            return
        reached = done * self.steps // total if total else 0
        if reached > self.printed:
            self.printed = reached
            print(f"{self.desc}: {done}/{total} ({100 * done / total:.0f} %)", file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
