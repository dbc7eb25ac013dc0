"""Per-utterance feature streams at 120 fps: speech prosody, head pose, MPEG-4 FAPs.

``extract_streams(corpus, utt)`` computes them; ``load_streams(corpus, utt, cache_dir=None)``
goes through the npz cache and raises :class:`SkippedUtterance` for an utterance skipped for a
documented reason (long marker gap, no voiced speech); ``load_usable_streams`` leaves those out
with one counted warning. ``synthesis.features.normalize`` holds speaker normalisation.
"""
from .cache import FEATURE_VERSION, load_streams, load_usable_streams
from .errors import SkippedUtterance, SkippedUtteranceWarning
from .extract import extract_streams
from .normalize import apply, fit_normalizer

__all__ = ["extract_streams", "load_streams", "load_usable_streams", "SkippedUtterance", "SkippedUtteranceWarning",
           "fit_normalizer", "apply", "FEATURE_VERSION"]
