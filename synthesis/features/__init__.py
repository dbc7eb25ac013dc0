"""Per-utterance feature streams at 120 fps: speech prosody, head pose, MPEG-4 FAPs.

``extract_streams(corpus, utt)`` computes them; ``load_streams(corpus, utt, cache_dir=None)``
goes through the npz cache; ``synthesis.features.normalize`` holds speaker normalisation.
"""
from .cache import FEATURE_VERSION, load_streams
from .extract import extract_streams
from .normalize import apply, fit_normalizer

__all__ = ["extract_streams", "load_streams", "fit_normalizer", "apply", "FEATURE_VERSION"]
