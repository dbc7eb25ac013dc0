"""One utterance's aligned streams: speech prosody, head pose and FAPs, all at 120 fps.

The motion's frame count T is the reference: the speech contours are sampled at the T motion frame
times, after checking that the audio lasts as long as the motion (within the corpus tolerance).
The head pose comes from the raw markers (MOCAP_hand in the synthetic corpus) by Arun's method
against the speaker's neutral face; a real IEMOCAP copy has no raw face markers, and its head pose
comes from MOCAP_head (degrees converted to radians).
"""
import numpy as np

from ..corpus.base import MARKERS, CorpusFormatError
from ..streams import EYEBROW_FAPS, Streams
from .faps import FaceFrame, markers_to_faps
from .gaps import fill_gaps, require_markers
from .headpose import RIGID_MARKERS, head_pose
from .neutral import neutral_face, neutral_sources
from .prosody import speech_features

EYEBROW_ROLES = ("brow_l_i", "brow_r_i", "brow_l_m", "brow_r_m", "brow_l_o", "brow_r_o")
_NEUTRAL_MEMO = {}


def speaker_neutral(corpus, speaker):
    """The speaker's NeutralFace and FaceFrame, memoised per corpus state in this process."""
    paths = [corpus.motion_path(u, "MOCAP_rotated") for u in neutral_sources(corpus, speaker)]
    key = (str(corpus.root.resolve()), speaker, tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in paths))
    if key not in _NEUTRAL_MEMO:
        neutral = neutral_face(corpus, speaker)
        missing = [MARKERS[i] for i in range(53) if not np.isfinite(neutral.face[i]).all()]
        if missing:
            utt_id, start, length = neutral.window
            raise CorpusFormatError(
                f"{corpus.motion_path(utt_id, 'MOCAP_rotated')}: markers {', '.join(missing)} are missing throughout "
                f"the neutral window (frames {start + 1}-{start + length}) chosen for {speaker}")
        if len(_NEUTRAL_MEMO) > 32:
            _NEUTRAL_MEMO.clear()
        _NEUTRAL_MEMO[key] = (neutral, FaceFrame.from_neutral(neutral.face))
    return _NEUTRAL_MEMO[key]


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


def extract_streams(corpus, utt, pitch_ranges=None):
    """Streams for ``utt`` (an Utterance or id): speech (T, 6), head (T, 3) rad, eyebrow (T, 6) ENS, faps/mask (T, 68)."""
    utt = corpus.utterance(utt) if isinstance(utt, str) else utt
    _, rotated = corpus.markers(utt)
    T = len(rotated)
    corpus.check_alignment(utt, T)
    neutral, frame = speaker_neutral(corpus, utt.speaker)
    rotated = fill_gaps(rotated)
    require_markers(rotated, frame.required_markers(EYEBROW_ROLES), corpus.motion_path(utt, "MOCAP_rotated"),
                    "eyebrow stream")
    if corpus.has_raw_face_markers(utt):
        head = head_from_markers(corpus, utt, neutral.face)
    else:
        head = head_from_mocap_head(corpus, utt)
    if len(head) != T:
        raise CorpusFormatError(
            f"{corpus.motion_path(utt, 'MOCAP_hand')}: {len(head)} head frames but MOCAP_rotated has {T}")
    faps, mask = markers_to_faps(rotated, frame, head)
    speech = speech_features(utt.wav_path, utt.gender, T, ranges=pitch_ranges)
    eyebrow = faps[:, EYEBROW_FAPS[0] - 1:EYEBROW_FAPS[-1]].copy()
    return Streams(utt.id, speech, head, eyebrow, faps, mask)
