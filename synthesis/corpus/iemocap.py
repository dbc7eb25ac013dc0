"""Reader for the IEMOCAP release layout (also written by the synthetic generator).

::

    SessionN/sentences/wav/<dialog>/<utt>.wav
    SessionN/sentences/MOCAP_rotated/<dialog>/<utt>.txt   face markers, head motion removed
    SessionN/sentences/MOCAP_hand/<dialog>/<utt>.txt      optional: hand markers (release), raw face markers (synthetic)
    SessionN/sentences/MOCAP_head/<dialog>/<utt>.txt      pitch roll yaw (deg), tra_x tra_y tra_z
    SessionN/dialog/EmoEvaluation/<dialog>.txt            [start - end]<TAB>utt<TAB>emo<TAB>[V, A, D]
    SessionN/dialog/transcriptions/<dialog>.txt           utt [start-end]: text

Utterance ids: ``Ses01F_impro01_F000`` is session 1, the Female actor wearing the markers,
improvisation 1, spoken by the Female actor, turn 000; scripted ones look like
``Ses03F_script01_1_M037``. Only turns whose speaker letter equals the wearer letter carry that
speaker's motion (``Utterance.has_motion``).

Malformed label files raise :class:`CorpusFormatError` with file and line. Utterances whose wav or
required motion files (MOCAP_rotated, MOCAP_head) are missing are skipped from listings with one
:class:`MissingFileWarning` that counts them; reading such a file directly raises
:class:`CorpusFormatError`. MOCAP_hand is optional. Problems the reader works around while indexing
(a transcription line without a timestamp, a dialog whose motion lives in another dialog's folder)
are kept in ``IemocapCorpus.problems`` with file and line and announced in one :class:`IndexWarning`.

``Ses05M_script01_1b`` has no motion folder of its own in the release; public tools take its motion
from ``Ses05M_script01_1``. The reader does the same per file (``MOTION_ALIASES``) when the own
folder is absent and the file is found there, and says so in ``problems``; otherwise the
utterances are skipped as missing files.
"""
import re
import struct
import warnings
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from . import mocap_format
from .base import EMOTION_CODES, FACE_MARKERS, MOCAP_FPS, CorpusFormatError, CorpusWarning, Utterance

MOTION_FOLDERS = ("MOCAP_rotated", "MOCAP_hand", "MOCAP_head")
REQUIRED_MOTION = ("MOCAP_rotated", "MOCAP_head")
MOTION_ALIASES = {"Ses05M_script01_1b": "Ses05M_script01_1"}
DEFAULT_LENGTH_TOLERANCE_S = 0.1
MAX_TRIM_FRAMES = 2
RELEASE_SAMPLE_RATE = 16000
WAV_FORMATS = {1: "PCM", 3: "IEEE float", 6: "A-law", 7: "mu-law", 0x11: "IMA ADPCM", 0x55: "MP3", 0xFFFE: "extensible"}

UTTERANCE_RE = re.compile(
    r"^(?P<dialog>Ses(?P<session>\d{2})(?P<wearer>[FM])_(?:impro\d{2}[a-z]?|script\d{2}_\d[a-z]?))"
    r"_(?P<speaker>[FM])(?P<turn>\d{3})$")
DIALOG_RE = re.compile(r"^Ses\d{2}[FM]_(?:impro\d{2}[a-z]?|script\d{2}_\d[a-z]?)$")
EMO_LINE_RE = re.compile(
    r"^\[(?P<start>\d+(?:\.\d+)?) - (?P<end>\d+(?:\.\d+)?)\]\t(?P<utt>\S+)\t(?P<emo>\S+)\t"
    r"\[(?P<v>-?\d+(?:\.\d+)?), (?P<a>-?\d+(?:\.\d+)?), (?P<d>-?\d+(?:\.\d+)?)\]\s*$")
# Spaces around the dash and a missing colon are written in some copies' lines (public parsers allow them)
TRANSCRIPT_RE = re.compile(
    r"^(?P<utt>\S+)\s+\[\s*(?P<start>\d+(?:\.\d+)?)\s*-\s*(?P<end>\d+(?:\.\d+)?)\s*\]\s*:?\s?(?P<text>.*)$")
UNTIMED_TRANSCRIPT_RE = re.compile(r"^(?P<utt>Ses\w+?)\s*:\s?(?P<text>.*)$")


class MissingFileWarning(CorpusWarning):
    """Utterances skipped because a file they need is missing."""


class EmptyFileError(CorpusFormatError):
    """A file of 0 bytes (some copies of the release hold empty wavs)."""


class IndexWarning(CorpusWarning):
    """Label or transcription lines the reader worked around while indexing (see ``IemocapCorpus.problems``)."""


class FrameCountWarning(CorpusWarning):
    """An utterance's motion files differ by a frame or two; its streams are trimmed to the shortest."""


class ResampledAudioWarning(CorpusWarning):
    """A wav at another rate than the release's 16 kHz; it is resampled to 16 kHz before analysis."""


@dataclass(frozen=True)
class Problem:
    """One thing found in a corpus: ``severity`` "fatal" (the corpus cannot be opened), "error" (a file
    is unusable) or "warning" (worked around); ``skipped`` says what is left out because of it ("" when
    nothing is). ``path`` may be a speaker id for a speaker-level finding."""

    severity: str
    path: str
    line: int
    message: str
    skipped: str = ""

    def __str__(self):
        where = f"{self.path}:{self.line}" if self.line else self.path
        tail = f" -> skipped: {self.skipped}" if self.skipped else ""
        return f"{self.severity}: {where}: {self.message}{tail}"


@dataclass(frozen=True)
class WavInfo:
    sample_rate: int
    channels: int
    bits: int
    n_frames: int

    @property
    def duration(self):
        return self.n_frames / self.sample_rate


def parse_utterance_id(utt_id):
    """Split an utterance id into its parts; raises ``ValueError`` for a name that is not IEMOCAP's."""
    match = UTTERANCE_RE.match(utt_id)
    if not match:
        raise ValueError(
            f"{utt_id!r} is not an IEMOCAP utterance name (expected e.g. Ses01F_impro01_F000 or Ses03F_script01_1_M037)")
    return match.groupdict()


class IemocapCorpus:
    """One corpus root in the IEMOCAP layout. ``metadata`` has at least corpus_id, synthetic, seed."""

    def __init__(self, root, metadata, length_tolerance_s=DEFAULT_LENGTH_TOLERANCE_S):
        self.root = Path(root)
        self.metadata = dict(metadata)
        self.length_tolerance_s = length_tolerance_s
        self.problems = []
        self._all = self._index()
        if self.problems:
            warnings.warn(f"{self.root}: {len(self.problems)} problem(s) worked around while indexing, first: "
                          f"{self.problems[0]}", IndexWarning, stacklevel=3)
        self._by_id = {u.id: u for u in self._all}

    @property
    def label(self) -> str:
        if self.metadata.get("synthetic"):
            return f"synthetic corpus {self.metadata['corpus_id']}"
        return "IEMOCAP"

    def __repr__(self):
        return f"<{self.label} at {self.root}: {len(self._all)} utterances>"

    def speakers(self) -> list[str]:
        """Speaker ids such as ``Ses01F``, sorted."""
        return sorted({u.speaker for u in self._all})

    def utterances(self, speaker: str | None = None, with_motion: bool = True) -> list[Utterance]:
        """Utterances sorted by id; ``with_motion`` keeps only turns of the marker wearer whose files exist."""
        chosen = [u for u in self._all if (speaker is None or u.speaker == speaker) and (u.has_motion or not with_motion)]
        needed = [(u, self._required_files(u, with_motion)) for u in chosen]
        missing = [(u, p) for u, paths in needed for p in paths if not p.exists()]
        if missing:
            skipped = {u.id for u, _ in missing}
            warnings.warn(
                f"{self.root}: skipped {len(skipped)} utterance(s) with missing files, first {missing[0][1]}",
                MissingFileWarning, stacklevel=2)
            chosen = [u for u in chosen if u.id not in skipped]
        return chosen

    def utterance(self, utt_id: str) -> Utterance:
        try:
            return self._by_id[utt_id]
        except KeyError:
            raise KeyError(f"{self.root}: no utterance {utt_id!r} in the EmoEvaluation files") from None

    def motion_path(self, utt, folder):
        """Path of ``utt``'s file in one of MOTION_FOLDERS (in the MOTION_ALIASES dialog's folder when
        the utterance's own dialog has no folder there and the alias holds the file)."""
        utt = self._resolve(utt)
        base = self._session_dir(utt) / "sentences" / folder
        own = base / utt.dialog / f"{utt.id}.txt"
        alias = MOTION_ALIASES.get(utt.dialog)
        if alias and not own.parent.is_dir() and (base / alias / own.name).exists():
            return base / alias / own.name
        return own

    def markers(self, utt: "Utterance | str") -> tuple[np.ndarray, np.ndarray]:
        """``times (T,), xyz (T, 55, 3)`` from MOCAP_rotated (head-stabilised), NaN where missing."""
        _, times, xyz = mocap_format.read_marker_file(self._motion_file(utt, "MOCAP_rotated"))
        return times, xyz

    def raw_markers(self, utt: "Utterance | str") -> tuple[np.ndarray, np.ndarray]:
        """``times (T,), xyz (T, 55, 3)`` of the markers before head motion was removed, from MOCAP_hand.

        The synthetic generator stores the raw face markers there. A real IEMOCAP release keeps hand
        markers in MOCAP_hand (or no file at all); ``has_raw_face_markers`` tells them apart, and this
        method raises :class:`CorpusFormatError` for the others.
        """
        path = self._motion_file(utt, "MOCAP_hand")
        if not self.has_raw_face_markers(utt):
            raise CorpusFormatError(
                f"{path}:1: MOCAP_hand does not list the 55 face markers (a real IEMOCAP release keeps hand "
                "markers here); use head() from MOCAP_head for the head pose")
        _, times, xyz = mocap_format.read_marker_file(path)
        return times, xyz

    def has_raw_face_markers(self, utt):
        """True when MOCAP_hand exists and lists the face markers (the synthetic corpus); head pose then
        comes from the markers, otherwise from MOCAP_head."""
        path = self._motion_file(utt, "MOCAP_hand")
        if not path.is_file():
            return False
        return mocap_format.header_names(path)[: len(FACE_MARKERS)] == FACE_MARKERS

    def head(self, utt: "Utterance | str") -> np.ndarray:
        """``(T, 6)``: pitch, roll, yaw in degrees (as IEMOCAP stores them), tra_x, tra_y, tra_z."""
        return mocap_format.read_head_file(self._motion_file(utt, "MOCAP_head"))[2]

    def audio_info(self, utt: "Utterance | str") -> "WavInfo":
        """The wav's :class:`WavInfo`; raises :class:`CorpusFormatError` saying why a file is not usable
        (missing, empty, not RIFF/WAVE, not PCM, more than one channel, cut short)."""
        return read_wav_info(self._resolve(utt).wav_path)

    def audio_duration(self, utt: "Utterance | str") -> float:
        """Length of the utterance's wav in seconds."""
        return self.audio_info(utt).duration

    def check_alignment(self, utt, n_frames, step=None, times=None):
        """Raise unless the audio lasts as long as ``n_frames`` motion frames, within ``length_tolerance_s``,
        and the first ``n_frames`` of ``times`` (the motion file's Time column, if given) lie within the audio.

        ``step`` is the motion file's frame step in seconds (the release's is 0.0083418 s); default 1/120.
        """
        utt = self._resolve(utt)
        audio = self.audio_duration(utt)
        step = step or 1 / MOCAP_FPS
        motion = n_frames * step
        rotated = self.motion_path(utt, "MOCAP_rotated")
        if abs(audio - motion) > self.length_tolerance_s:
            raise CorpusFormatError(
                f"{utt.wav_path}: lasts {audio:.3f} s, but {rotated} has {n_frames} "
                f"frames ({motion:.3f} s at {1 / step:.2f} fps); the tolerance is {self.length_tolerance_s} s")
        if times is not None and n_frames:
            first, last = float(times[0]), float(times[n_frames - 1])
            if first < -self.length_tolerance_s or last > audio + self.length_tolerance_s:
                # Speech contours are sampled at these times: outside the wav they would be its edge values
                # repeated (a dialog's clock, say, instead of the utterance's), with no error of their own.
                raise CorpusFormatError(
                    f"{rotated}: its Time column runs from {first:.3f} to {last:.3f} s, but {utt.wav_path} lasts "
                    f"{audio:.3f} s; Time counts seconds from the utterance's start (the tolerance is "
                    f"{self.length_tolerance_s} s)")

    def source_files(self, utt, with_motion=True):
        """The files an utterance's features are computed from (for cache keys): the required ones and
        MOCAP_hand when it holds raw face markers (the release's hand markers are not used)."""
        utt = self._resolve(utt)
        files = self._required_files(utt, with_motion)
        if with_motion and utt.has_motion and self.has_raw_face_markers(utt):
            files.append(self.motion_path(utt, "MOCAP_hand"))
        return files

    # -- internals ---------------------------------------------------------------------------

    def _resolve(self, utt):
        return self.utterance(utt) if isinstance(utt, str) else utt

    def _session_dir(self, utt):
        return self._session_dirs[utt.session]

    def _motion_file(self, utt, folder):
        utt = self._resolve(utt)
        if not utt.has_motion:
            raise CorpusFormatError(
                f"{utt.id}: spoken by {utt.gender} while the {utt.dialog[5]} actor wore the markers; it has no "
                "motion of its speaker")
        return self.motion_path(utt, folder)

    def _required_files(self, utt, with_motion):
        files = [utt.wav_path]
        if with_motion and utt.has_motion:
            files += [self.motion_path(utt, folder) for folder in REQUIRED_MOTION]
        return files

    @cached_property
    def _session_dirs(self):
        sessions = {}
        for path in sorted(self.root.glob("Session*")):
            match = re.fullmatch(r"Session(\d+)", path.name)
            if match and path.is_dir():
                sessions[int(match.group(1))] = path
        if not sessions:
            raise CorpusFormatError(f"{self.root}: no SessionN folders; not a corpus in the IEMOCAP layout")
        return sessions

    def _index(self):
        utterances = []
        for session, session_dir in self._session_dirs.items():
            emo_dir = session_dir / "dialog" / "EmoEvaluation"
            if not emo_dir.is_dir():
                raise CorpusFormatError(f"{emo_dir}: folder is missing (emotion labels are required)")
            # Only the dialog files themselves: Categorical/ and Attribute/ hold per-evaluator files,
            # and macOS copies add "._<name>" resource files, which the "Ses*" pattern leaves out.
            for emo_file in sorted(emo_dir.glob("Ses*.txt")):
                if not DIALOG_RE.match(emo_file.stem):
                    continue
                if not emo_file.is_file():
                    raise CorpusFormatError(f"{emo_file}: not a file (a dialog's emotion labels are a text file)")
                transcript_file = session_dir / "dialog" / "transcriptions" / emo_file.name
                transcripts = _read_transcripts(transcript_file, self.problems)
                for fields in _read_emo_evaluation(emo_file, session):
                    utterances.append(self._make_utterance(session_dir, fields, transcripts.get(fields["id"], "")))
                self._note_alias(session_dir, emo_file.stem)
        seen = set()
        for u in utterances:
            if u.id in seen:
                raise CorpusFormatError(f"{self.root}: utterance {u.id} is labelled twice")
            seen.add(u.id)
        return sorted(utterances, key=lambda u: u.id)

    def _note_alias(self, session_dir, dialog):
        alias = MOTION_ALIASES.get(dialog)
        rotated = session_dir / "sentences" / "MOCAP_rotated"
        if alias and not (rotated / dialog).is_dir() and (rotated / alias).is_dir():
            self.problems.append(Problem(
                "warning", str(rotated / dialog), 0,
                f"no motion folder of its own; its utterances' motion files are looked up in {rotated / alias} "
                "(as public IEMOCAP tools do); those not found there are skipped as missing files"))

    def _make_utterance(self, session_dir, fields, transcript):
        parts = parse_utterance_id(fields["id"])
        return Utterance(
            id=fields["id"],
            speaker=f"Ses{parts['session']}{parts['speaker']}",
            gender=parts["speaker"],
            session=int(parts["session"]),
            dialog=parts["dialog"],
            emotion=fields["emotion"],
            wav_path=session_dir / "sentences" / "wav" / parts["dialog"] / f"{fields['id']}.wav",
            transcript=transcript,
            start=fields["start"],
            end=fields["end"],
            has_motion=parts["speaker"] == parts["wearer"],
            vad=fields["vad"],
        )


def _read_emo_evaluation(path, session):
    """Yield dicts (id, emotion, start, end, vad) from an EmoEvaluation file; lines starting '[' must be turn
    lines, and there must be one: a dialog file without turns would drop the dialog unannounced."""
    turns = 0
    # utf-8-sig: a byte-order mark (an editor's) would hide a first line's '['
    for lineno, line in enumerate(path.read_text(encoding="utf-8-sig", errors="replace").splitlines(), 1):
        if not line.startswith("["):
            continue
        turns += 1
        match = EMO_LINE_RE.match(line)
        if not match:
            raise CorpusFormatError(
                f"{path}:{lineno}: not a turn line; expected '[start - end]<TAB>utterance<TAB>emotion<TAB>[V, A, D]' "
                f"(format checked strictly), found {line[:80]!r}")
        utt_id, emotion = match["utt"], match["emo"]
        try:
            parts = parse_utterance_id(utt_id)
        except ValueError as exc:
            raise CorpusFormatError(f"{path}:{lineno}: {exc}") from None
        if parts["dialog"] != path.stem or int(parts["session"]) != session:
            raise CorpusFormatError(f"{path}:{lineno}: utterance {utt_id} does not belong to dialog {path.stem}")
        if emotion not in EMOTION_CODES:
            raise CorpusFormatError(
                f"{path}:{lineno}: unknown emotion code {emotion!r}; expected one of {' '.join(EMOTION_CODES)}")
        start, end = float(match["start"]), float(match["end"])
        if end <= start:
            raise CorpusFormatError(f"{path}:{lineno}: turn ends ({end}) before it starts ({start})")
        vad = (float(match["v"]), float(match["a"]), float(match["d"]))
        if not all(np.isfinite(vad)) or not np.isfinite(end):
            raise CorpusFormatError(f"{path}:{lineno}: a time or a [V, A, D] value is out of range: {line[:80]!r}")
        yield {"id": utt_id, "emotion": emotion, "start": start, "end": end, "vad": vad}
    if not turns:
        raise CorpusFormatError(f"{path}: no turn lines ('[start - end]<TAB>utterance<TAB>emotion<TAB>[V, A, D]'); "
                                "a dialog's EmoEvaluation file lists its turns")


def _read_transcripts(path, problems):
    """``{utterance id: text}``. Lines of other forms (speaker-only lines, ``..._MXX0`` noise turns) are not
    utterances. A line naming an utterance without the ``[start-end]`` timestamp keeps its text and is
    recorded in ``problems`` (the turn's times come from EmoEvaluation); any other form naming an
    utterance is recorded in ``problems`` too and leaves that text empty: no feature or stimulus reads the
    transcriptions, so a line there never makes the corpus unusable. Text that is not UTF-8 is read as
    Windows-1252 (what such a file's editor most likely wrote), recorded in ``problems``."""
    if not path.exists():
        return {}
    if not path.is_file():
        raise CorpusFormatError(f"{path}: not a file (a dialog's transcription is a text file)")
    texts = {}
    raw = path.read_bytes()
    try:
        content = raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        content = raw.decode("cp1252", errors="replace")
        problems.append(Problem("warning", str(path), raw[:error.start].count(b"\n") + 1,
                                "not UTF-8; read as Windows-1252 (check its non-ASCII text)"))
    for lineno, line in enumerate(content.splitlines(), 1):
        match = TRANSCRIPT_RE.match(line)
        if match and UTTERANCE_RE.match(match["utt"]):
            texts[match["utt"]] = match["text"].strip()
            continue
        bare = UNTIMED_TRANSCRIPT_RE.match(line)
        if bare and UTTERANCE_RE.match(bare["utt"]):
            texts[bare["utt"]] = bare["text"].strip()
            problems.append(Problem(
                "warning", str(path), lineno,
                f"transcription of {bare['utt']} has no [start-end] timestamp; text kept, times taken from "
                "EmoEvaluation"))
            continue
        first = re.split(r"[\s:\[]", line, maxsplit=1)[0]
        if UTTERANCE_RE.match(first):
            problems.append(Problem(
                "warning", str(path), lineno,
                f"expected 'utterance [start-end]: text', found {line[:80]!r}; the transcription of {first} is "
                "left empty"))
    return texts


def common_length(utt_id, lengths):
    """The frame count shared by the streams ``{path: frames}``: the shortest, with a counted
    :class:`FrameCountWarning` when the others are at most ``MAX_TRIM_FRAMES`` longer; a bigger
    difference raises :class:`CorpusFormatError` naming the short file."""
    shortest = min(lengths, key=lengths.get)
    longest = max(lengths, key=lengths.get)
    n, m = lengths[shortest], lengths[longest]
    if m - n > MAX_TRIM_FRAMES:
        raise CorpusFormatError(
            f"{shortest}: {n} frames, but {longest} has {m}; the files of {utt_id} differ by more than "
            f"{MAX_TRIM_FRAMES} frames (a file cut short?)")
    if m != n:
        warnings.warn(
            f"{shortest}: {n} frames, {m - n} fewer than {longest}; {utt_id}'s streams trimmed to {n} frames",
            FrameCountWarning, stacklevel=2)
    return n


def read_wav_info(path):
    """Parse a wav's RIFF header into :class:`WavInfo`, with a message that says why a file is not usable."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(1 << 16)
            size = fh.seek(0, 2)
    except FileNotFoundError:
        raise CorpusFormatError(f"{path}: file is missing") from None
    except IsADirectoryError:
        raise CorpusFormatError(f"{path}: is a folder, not a wav file") from None
    if size == 0:
        raise EmptyFileError(f"{path}: the wav file is empty (0 bytes); some copies of the release hold empty wavs")
    if len(head) < 12 or head[:4] != b"RIFF" or head[8:12] != b"WAVE":
        raise CorpusFormatError(f"{path}: not a RIFF/WAVE file (starts with {head[:12]!r}, {size} bytes)")
    fmt, data_at, data_size, offset = None, None, None, 12
    while offset + 8 <= len(head):
        chunk, length = head[offset:offset + 4], struct.unpack("<I", head[offset + 4:offset + 8])[0]
        if chunk == b"fmt " and offset + 8 + 16 <= len(head):
            fmt = struct.unpack("<HHIIHH", head[offset + 8:offset + 24])
            if fmt[0] == 0xFFFE and length >= 40 and offset + 8 + 26 <= len(head):
                fmt = (struct.unpack("<H", head[offset + 32:offset + 34])[0],) + fmt[1:]   # the sub-format
        elif chunk == b"data":
            data_at, data_size = offset + 8, length
            break
        offset += 8 + length + (length & 1)
    if fmt is None:
        raise CorpusFormatError(f"{path}: no 'fmt ' chunk in the first 64 KiB; not a wav file this reader can use")
    tag, channels, rate, _, block, bits = fmt
    if tag != 1:
        name = WAV_FORMATS.get(tag, "unknown")
        raise CorpusFormatError(
            f"{path}: WAV format tag {tag} ({name}) is not PCM; the release's wavs are 16-bit PCM (convert with "
            "e.g. 'ffmpeg -i IN -c:a pcm_s16le OUT')")
    if channels != 1:
        raise CorpusFormatError(
            f"{path}: {channels} channels; sentence wavs of the release are mono (a dialog-level stereo wav in the "
            "sentences folder?), and the reader does not choose a channel for you")
    if rate <= 0 or block <= 0:
        raise CorpusFormatError(f"{path}: invalid fmt chunk (rate {rate}, block size {block})")
    if data_at is None:
        raise CorpusFormatError(f"{path}: no 'data' chunk (the file holds no samples)")
    available = size - data_at
    if data_size > available:
        raise CorpusFormatError(
            f"{path}: the data chunk declares {data_size} bytes but the file holds {available}; the file is cut short")
    return WavInfo(sample_rate=rate, channels=channels, bits=bits, n_frames=data_size // block)

