"""Corpus access: ``open_corpus(root)`` reads IEMOCAP or a synthetic corpus in the same layout.

A root holding ``metadata.json`` with ``"synthetic": true`` is labelled ``synthetic corpus <id>``
everywhere its numbers appear; a root without that file is a real IEMOCAP copy.
"""
import json
from pathlib import Path
from typing import Any

from .base import MARKERS, CorpusError, CorpusFormatError, CorpusWarning, Utterance
from .iemocap import IemocapCorpus

METADATA_FILE = "metadata.json"
IEMOCAP_METADATA = {"corpus_id": "IEMOCAP", "synthetic": False, "seed": None}


def read_metadata(root: "str | Path") -> dict:
    """The corpus metadata dict (corpus_id, synthetic, seed, ...); IEMOCAP's when the root has no metadata file."""
    path = Path(root) / METADATA_FILE
    if not path.exists():
        return dict(IEMOCAP_METADATA)
    try:
        metadata = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise CorpusFormatError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(metadata, dict):
        raise CorpusFormatError(f"{path}: expected a JSON object")
    missing = [key for key in ("corpus_id", "synthetic", "seed") if key not in metadata]
    if missing:
        raise CorpusFormatError(f"{path}: missing field(s) {', '.join(missing)}")
    if not isinstance(metadata["synthetic"], bool):
        raise CorpusFormatError(f"{path}: field 'synthetic' must be true or false, found {metadata['synthetic']!r}")
    return metadata


def open_corpus(root: "str | Path", **options: Any) -> IemocapCorpus:
    """Open a corpus root (IEMOCAP layout). ``options`` go to :class:`IemocapCorpus` (e.g. length_tolerance_s)."""
    root = Path(root)
    if not root.is_dir():
        raise CorpusFormatError(f"{root}: corpus folder does not exist")
    return IemocapCorpus(root, read_metadata(root), **options)


__all__ = ["open_corpus", "read_metadata", "IemocapCorpus", "Utterance", "CorpusError", "CorpusFormatError", "CorpusWarning",
           "MARKERS"]
