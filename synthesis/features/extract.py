"""One utterance's aligned streams: speech prosody, head pose and FAPs, all at 120 fps.

The motion's frame count T is the reference: the speech contours are sampled at the motion file's
own frame times (the release's step is 0.0083418 s, not exactly 1/120 s), after checking that the
audio lasts as long as the motion (within the corpus tolerance). The head pose comes from the raw
markers (MOCAP_hand in the synthetic corpus) by Arun's method against the speaker's neutral face;
a real IEMOCAP copy has no raw face markers (its MOCAP_hand holds hand markers, or is absent), and
its head pose comes from MOCAP_head (degrees converted to radians). Streams whose frame counts
differ by at most ``MAX_TRIM_FRAMES`` are trimmed to the shortest with a counted warning.
"""
import warnings
import weakref

import numpy as np

from ..corpus.base import CorpusFormatError, Utterance
from ..corpus.iemocap import (RELEASE_SAMPLE_RATE, EmptyFileError, IemocapCorpus, ResampledAudioWarning,
                              common_length)
from ..streams import EYEBROW_FAPS, Streams
from .errors import SkippedUtterance
from .faps import FaceFrame, markers_to_faps
from .gaps import fill_gaps, require_markers
from .headpose import RIGID_MARKERS, head_pose
from .neutral import neutral_candidates, neutral_face
from .prosody import speech_features

EYEBROW_ROLES = ("brow_l_i", "brow_r_i", "brow_l_m", "brow_r_m", "brow_l_o", "brow_r_o")
_NEUTRAL_MEMO: dict = {}
_CANDIDATES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class EmptyAudioError(CorpusFormatError, SkippedUtterance):
    """The utterance's wav holds no bytes: skipped, as the release's known empty wavs are."""


class NeutralMarkerError(SkippedUtterance):
    """A marker the eyebrow or head stream needs is missing from all of the speaker's neutral material."""


def speaker_neutral(corpus, speaker):
    """The speaker's NeutralFace and FaceFrame, memoised per corpus state in this process.

    The candidate list is listed once per corpus object and speaker (listing checks every file of
    the speaker, and this runs for every utterance); the memo key holds each candidate's size and
    modification time, so an edited neutral file is searched again.
    """
    listed = _CANDIDATES.setdefault(corpus, {})
    if speaker not in listed:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")      # the no-neutral warning is given once, by neutral_face
            listed[speaker] = [corpus.motion_path(u, "MOCAP_rotated") for u in neutral_candidates(corpus, speaker)]
    key = (str(corpus.root.resolve()), speaker, tuple(_stamp(p) for p in listed[speaker]))
    if key not in _NEUTRAL_MEMO:
        neutral = neutral_face(corpus, speaker)
        if len(_NEUTRAL_MEMO) > 32:
            _NEUTRAL_MEMO.clear()
        _NEUTRAL_MEMO[key] = (neutral, FaceFrame.from_neutral(neutral.face))
    return _NEUTRAL_MEMO[key]


def _stamp(path):
    try:
        stat = path.stat()
    except FileNotFoundError:
        return str(path), None, None
    return str(path), stat.st_mtime_ns, stat.st_size


def _require_neutral(neutral, names, speaker, what):
    lacking = [n for n in names if n in neutral.missing]
    if lacking:
        raise NeutralMarkerError(
            f"{speaker}: marker(s) {', '.join(lacking)} (needed for the {what}) missing from all of the speaker's "
            f"neutral material ({len(neutral.utterance_ids)} neutral utterance(s) searched)")


def head_from_markers(corpus, utt, neutral):
    """(T, 3) pitch, roll, yaw in radians from the raw markers against ``neutral`` (55, 3)."""
    raw = fill_gaps(corpus.raw_markers(utt)[1])
    require_markers(raw, RIGID_MARKERS, corpus.motion_path(utt, "MOCAP_hand"), "head pose")
    return head_pose(raw, neutral)


def head_from_mocap_head(corpus, utt):
    """(T, 3) pitch, roll, yaw in radians from MOCAP_head (stored in degrees)."""
    angles = np.radians(corpus.head(utt)[:, :3])
    filled = fill_gaps(angles[:, None, :])[:, 0]
    if not np.isfinite(filled).all():
        raise CorpusFormatError(f"{corpus.motion_path(utt, 'MOCAP_head')}: head angles missing for more than the gap limit")
    return filled


def extract_streams(corpus: IemocapCorpus, utt: "Utterance | str", pitch_ranges: dict | None = None) -> Streams:
    """Streams for ``utt`` (an Utterance or id): speech (T, 6), head (T, 3) rad, eyebrow (T, 6) ENS, faps/mask (T, 68)."""
    utt = corpus.utterance(utt) if isinstance(utt, str) else utt
    try:
        info = corpus.audio_info(utt)
    except EmptyFileError as exc:
        raise EmptyAudioError(str(exc)) from None
    times, rotated = corpus.markers(utt)
    neutral, frame = speaker_neutral(corpus, utt.speaker)
    eyebrow_markers = frame.required_markers(EYEBROW_ROLES)
    _require_neutral(neutral, eyebrow_markers, utt.speaker, "eyebrow stream")
    rotated_path = corpus.motion_path(utt, "MOCAP_rotated")
    if corpus.has_raw_face_markers(utt):
        _require_neutral(neutral, ["MNOSE"], utt.speaker, "head pose")
        head_path = corpus.motion_path(utt, "MOCAP_hand")
        head = head_from_markers(corpus, utt, neutral.face)
    else:
        head_path = corpus.motion_path(utt, "MOCAP_head")
        head = head_from_mocap_head(corpus, utt)
    T = common_length(utt.id, {rotated_path: len(rotated), head_path: len(head)})
    times, rotated, head = times[:T], rotated[:T], head[:T]
    step = float(np.median(np.diff(times))) if T > 1 else None
    corpus.check_alignment(utt, T, step, times)
    rotated = fill_gaps(rotated)
    require_markers(rotated, eyebrow_markers, rotated_path, "eyebrow stream")
    faps, mask = markers_to_faps(rotated, frame, head)
    if info.sample_rate != RELEASE_SAMPLE_RATE:
        warnings.warn(f"{utt.wav_path}: sampled at {info.sample_rate} Hz, not the release's {RELEASE_SAMPLE_RATE}; "
                      f"resampled to {RELEASE_SAMPLE_RATE} Hz before analysis", ResampledAudioWarning, stacklevel=2)
    # Frame k's time is where the motion file says it is, from the start of the utterance's wav.
    speech = speech_features(utt.wav_path, utt.gender, T, ranges=pitch_ranges, times=times,
                             sample_rate=RELEASE_SAMPLE_RATE)
    eyebrow = faps[:, EYEBROW_FAPS[0] - 1:EYEBROW_FAPS[-1]].copy()
    return Streams(utt.id, speech, head, eyebrow, faps, mask)
