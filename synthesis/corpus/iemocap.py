"""Reader for the IEMOCAP release layout (also written by the synthetic generator).

::

    SessionN/sentences/wav/<dialog>/<utt>.wav
    SessionN/sentences/MOCAP_rotated/<dialog>/<utt>.txt   face markers, head motion removed
    SessionN/sentences/MOCAP_hand/<dialog>/<utt>.txt      raw markers (see raw_markers)
    SessionN/sentences/MOCAP_head/<dialog>/<utt>.txt      pitch roll yaw (deg), tra_x tra_y tra_z
    SessionN/dialog/EmoEvaluation/<dialog>.txt            [start - end]<TAB>utt<TAB>emo<TAB>[V, A, D]
    SessionN/dialog/transcriptions/<dialog>.txt           utt [start-end]: text

Utterance ids: ``Ses01F_impro01_F000`` is session 1, the Female actor wearing the markers,
improvisation 1, spoken by the Female actor, turn 000; scripted ones look like
``Ses03F_script01_1_M037``. Only turns whose speaker letter equals the wearer letter carry that
speaker's motion (``Utterance.has_motion``).

Malformed label files raise :class:`CorpusFormatError` with file and line. Utterances whose wav or
motion files are missing are skipped from listings with one :class:`MissingFileWarning` that
counts them; reading such a file directly raises :class:`CorpusFormatError`.
"""
import re
import warnings
import wave
from functools import cached_property
from pathlib import Path

from . import mocap_format
from .base import EMOTION_CODES, FACE_MARKERS, MOCAP_FPS, CorpusFormatError, Utterance

MOTION_FOLDERS = ("MOCAP_rotated", "MOCAP_hand", "MOCAP_head")
DEFAULT_LENGTH_TOLERANCE_S = 0.1

UTTERANCE_RE = re.compile(
    r"^(?P<dialog>Ses(?P<session>\d{2})(?P<wearer>[FM])_(?:impro\d{2}[a-z]?|script\d{2}_\d[a-z]?))"
    r"_(?P<speaker>[FM])(?P<turn>\d{3})$")
DIALOG_RE = re.compile(r"^Ses\d{2}[FM]_(?:impro\d{2}[a-z]?|script\d{2}_\d[a-z]?)$")
EMO_LINE_RE = re.compile(
    r"^\[(?P<start>\d+(?:\.\d+)?) - (?P<end>\d+(?:\.\d+)?)\]\t(?P<utt>\S+)\t(?P<emo>\S+)\t"
    r"\[(?P<v>-?\d+(?:\.\d+)?), (?P<a>-?\d+(?:\.\d+)?), (?P<d>-?\d+(?:\.\d+)?)\]\s*$")
TRANSCRIPT_RE = re.compile(r"^(?P<utt>\S+) \[(?P<start>\d+(?:\.\d+)?)-(?P<end>\d+(?:\.\d+)?)\]: ?(?P<text>.*)$")


class MissingFileWarning(UserWarning):
    """Utterances skipped because a file they need is missing."""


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
        self._all = self._index()
        self._by_id = {u.id: u for u in self._all}

    @property
    def label(self):
        if self.metadata.get("synthetic"):
            return f"synthetic corpus {self.metadata['corpus_id']}"
        return "IEMOCAP"

    def __repr__(self):
        return f"<{self.label} at {self.root}: {len(self._all)} utterances>"

    def speakers(self):
        """Speaker ids such as ``Ses01F``, sorted."""
        return sorted({u.speaker for u in self._all})

    def utterances(self, speaker=None, with_motion=True):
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

    def utterance(self, utt_id):
        try:
            return self._by_id[utt_id]
        except KeyError:
            raise KeyError(f"{self.root}: no utterance {utt_id!r} in the EmoEvaluation files") from None

    def motion_path(self, utt, folder):
        """Path of ``utt``'s file in one of MOTION_FOLDERS."""
        utt = self._resolve(utt)
        return self._session_dir(utt) / "sentences" / folder / utt.dialog / f"{utt.id}.txt"

    def markers(self, utt):
        """``times (T,), xyz (T, 55, 3)`` from MOCAP_rotated (head-stabilised), NaN where missing."""
        _, times, xyz = mocap_format.read_marker_file(self._motion_file(utt, "MOCAP_rotated"))
        return times, xyz

    def raw_markers(self, utt):
        """``times (T,), xyz (T, 55, 3)`` of the markers before head motion was removed, from MOCAP_hand.

        The synthetic generator stores the raw face markers there. A real IEMOCAP release keeps hand
        markers in MOCAP_hand; ``has_raw_face_markers`` tells the two apart, and this method raises
        :class:`CorpusFormatError` for the latter.
        """
        path = self._motion_file(utt, "MOCAP_hand")
        if not self.has_raw_face_markers(utt):
            raise CorpusFormatError(
                f"{path}:1: MOCAP_hand does not list the 55 face markers (a real IEMOCAP release keeps hand "
                "markers here); use head() from MOCAP_head for the head pose")
        _, times, xyz = mocap_format.read_marker_file(path)
        return times, xyz

    def has_raw_face_markers(self, utt):
        return mocap_format.header_names(self._motion_file(utt, "MOCAP_hand"))[: len(FACE_MARKERS)] == FACE_MARKERS

    def head(self, utt):
        """``(T, 6)``: pitch, roll, yaw in degrees (as IEMOCAP stores them), tra_x, tra_y, tra_z."""
        return mocap_format.read_head_file(self._motion_file(utt, "MOCAP_head"))[2]

    def audio_duration(self, utt):
        """Length of the utterance's wav in seconds."""
        path = self._resolve(utt).wav_path
        try:
            with wave.open(str(path), "rb") as wav:
                return wav.getnframes() / wav.getframerate()
        except FileNotFoundError:
            raise CorpusFormatError(f"{path}: file is missing") from None
        except (wave.Error, EOFError) as exc:
            raise CorpusFormatError(f"{path}: not a PCM wav file ({exc})") from None

    def check_alignment(self, utt, n_frames):
        """Raise unless the audio lasts as long as ``n_frames`` motion frames, within ``length_tolerance_s``."""
        utt = self._resolve(utt)
        audio = self.audio_duration(utt)
        motion = n_frames / MOCAP_FPS
        if abs(audio - motion) > self.length_tolerance_s:
            raise CorpusFormatError(
                f"{utt.wav_path} lasts {audio:.3f} s but {self.motion_path(utt, 'MOCAP_rotated')} has {n_frames} "
                f"frames ({motion:.3f} s at {MOCAP_FPS} fps); the tolerance is {self.length_tolerance_s} s")

    def source_files(self, utt, with_motion=True):
        """The files an utterance's features are computed from (for cache keys)."""
        return self._required_files(self._resolve(utt), with_motion)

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
            files += [self.motion_path(utt, folder) for folder in MOTION_FOLDERS]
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
            for emo_file in sorted(emo_dir.glob("Ses*.txt")):
                if not DIALOG_RE.match(emo_file.stem):
                    continue
                transcripts = _read_transcripts(session_dir / "dialog" / "transcriptions" / emo_file.name)
                for fields in _read_emo_evaluation(emo_file, session):
                    utterances.append(self._make_utterance(session_dir, fields, transcripts.get(fields["id"], "")))
        seen = set()
        for u in utterances:
            if u.id in seen:
                raise CorpusFormatError(f"{self.root}: utterance {u.id} is labelled twice")
            seen.add(u.id)
        return sorted(utterances, key=lambda u: u.id)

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
    """Yield dicts (id, emotion, start, end, vad) from an EmoEvaluation file; lines starting '[' must be turn lines."""
    for lineno, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        if not line.startswith("["):
            continue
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
        yield {"id": utt_id, "emotion": emotion, "start": start, "end": end,
               "vad": (float(match["v"]), float(match["a"]), float(match["d"]))}


def _read_transcripts(path):
    """``{utterance id: text}``. Lines of other forms (e.g. ``..._MXX0`` overlap turns) are not utterances."""
    if not path.exists():
        return {}
    texts = {}
    for lineno, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        first = line.split(" ", 1)[0]
        if not UTTERANCE_RE.match(first):
            continue
        match = TRANSCRIPT_RE.match(line)
        if not match:
            raise CorpusFormatError(
                f"{path}:{lineno}: expected 'utterance [start-end]: text' (format checked strictly), found {line[:80]!r}")
        texts[match["utt"]] = match["text"].strip()
    return texts

