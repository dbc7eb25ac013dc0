"""The corpus contract shared by the IEMOCAP reader and the synthetic generator.

Both sources use the IEMOCAP release layout on disk, so one reader loads either.
"""
from dataclasses import dataclass, field
from pathlib import Path

# Nominal motion-capture rate. The release's step is 0.0083418 s (119.88 fps); streams keep the
# nominal 120 and the speech contours are sampled at the motion file's own frame times.
MOCAP_FPS = 120

# Marker order of IEMOCAP's MOCAP_* files: 53 face markers, then the two head markers.
FACE_MARKERS = (
    [f"CH{i}" for i in range(1, 4)]
    + [f"FH{i}" for i in range(1, 4)]
    + [f"LC{i}" for i in range(1, 9)]
    + [f"RC{i}" for i in range(1, 9)]
    + ["LLID", "RLID", "MH", "MNOSE", "LNSTRL", "TNOSE", "RNSTRL"]
    + [f"LBM{i}" for i in range(4)]
    + [f"RBM{i}" for i in range(4)]
    + [f"LBRO{i}" for i in range(1, 5)]
    + [f"RBRO{i}" for i in range(1, 5)]
    + [f"Mou{i}" for i in range(1, 9)]
)
HEAD_MARKERS = ["LHD", "RHD"]
MARKERS = FACE_MARKERS + HEAD_MARKERS
assert len(MARKERS) == 55

EMOTION_CODES = ("neu", "hap", "ang", "sad", "fru", "exc", "sur", "fea", "dis", "oth", "xxx")


@dataclass(frozen=True)
class Utterance:
    """One speaking turn. ``has_motion`` is true when the speaker wore the markers."""

    id: str
    speaker: str          # e.g. "Ses01F": session 1, female actor
    gender: str           # "F" or "M"
    session: int
    dialog: str           # e.g. "Ses01F_impro01"
    emotion: str          # one of EMOTION_CODES
    wav_path: Path
    transcript: str = ""
    start: float = 0.0    # seconds within the dialog
    end: float = 0.0
    has_motion: bool = True
    vad: tuple = field(default=(), compare=False)


class CorpusError(ValueError):
    """The corpus cannot serve what was asked of it (a speaker it lacks, or one without motion); the message
    says which and what the corpus has. The command line prints it without a traceback."""


class CorpusFormatError(CorpusError):
    """A corpus file that does not have the expected IEMOCAP format; the message names the file and line."""


class CorpusWarning(UserWarning):
    """A problem the reader worked around (a skipped row, trimmed frames, resampled audio); the message
    names the file and says what was done. ``corpus check`` and ``features build`` count them."""
