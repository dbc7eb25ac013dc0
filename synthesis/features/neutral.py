"""Each speaker's neutral face: the mean marker position over a 1-s window of neutral pose.

The paper averages the markers over a 1-s window "in which the actors had a neutral pose". Here
the window is chosen from the speaker's first few neutral-labelled utterances (by id) as the
120 frames with the least marker movement around their own mean, in the head-stabilised
(MOCAP_rotated) coordinates. A speaker without neutral utterances falls back to their first
utterances of any emotion, with a warning.
"""
import warnings
from dataclasses import dataclass

import numpy as np

from ..corpus.base import MOCAP_FPS
from .gaps import fill_gaps

WINDOW_S = 1.0
MAX_UTTERANCES = 3
_STRIDE = 6


class NoNeutralWarning(UserWarning):
    """A speaker has no neutral utterance with motion; the neutral face comes from other utterances."""


@dataclass
class NeutralFace:
    face: np.ndarray          # (55, 3), NaN for markers missing throughout the window
    utterance_ids: tuple      # the utterances searched
    window: tuple             # (utterance id, first frame, frame count) of the chosen window


def neutral_sources(corpus, speaker):
    """The utterances searched for ``speaker``'s neutral window."""
    own = corpus.utterances(speaker=speaker)
    neutral = [u for u in own if u.emotion == "neu"]
    if not neutral:
        warnings.warn(f"{corpus.label}: {speaker} has no neutral utterance with motion; using "
                      f"{min(len(own), MAX_UTTERANCES)} others for the neutral face", NoNeutralWarning, stacklevel=2)
    chosen = (neutral or own)[:MAX_UTTERANCES]
    if not chosen:
        raise ValueError(f"{corpus.label}: {speaker} has no utterance with motion")
    return chosen


def neutral_face(corpus, speaker, window_s=WINDOW_S):
    """The speaker's :class:`NeutralFace`."""
    size = int(round(window_s * MOCAP_FPS))
    best = None
    sources = neutral_sources(corpus, speaker)
    for utt in sources:
        xyz = fill_gaps(corpus.markers(utt)[1])
        n = len(xyz)
        for start in range(0, max(n - size, 0) + 1, _STRIDE):
            window = xyz[start:start + size]
            finite = np.isfinite(window).all(axis=(0, 2))
            if finite.sum() < 3:
                continue
            spread = np.mean((window[:, finite] - window[:, finite].mean(axis=0)) ** 2)
            if best is None or spread < best[0]:
                best = (spread, utt.id, start, len(window), window)
    if best is None:
        raise ValueError(f"{corpus.label}: no usable window of markers for {speaker}'s neutral face")
    _, utt_id, start, length, window = best
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # all-NaN markers stay NaN
        face = np.nanmean(window, axis=0)
    return NeutralFace(face, tuple(u.id for u in sources), (utt_id, start, length))
