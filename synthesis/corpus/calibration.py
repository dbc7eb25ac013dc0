"""The calibration table: the paper's "Original" row of Table I computed on a corpus.

Per utterance with motion, the first canonical correlation between the original head (3-D) and
eyebrow (6-D) streams, speech (6-D) and head, and speech and eyebrow; mean and standard deviation
per speaker, then averaged over speakers as the paper does (Section VI-B1).
"""
import numpy as np

from ..evaluate.cca import first_canonical_correlation
from ..parallel import run_tasks

# Table I, row "Original", IEMOCAP (Mariooryad & Busso 2012): mean (std) over utterances.
PAIRS = (
    ("head_eyebrow", "original head vs original eyebrow", 0.89, 0.086),
    ("speech_head", "speech vs original head", 0.78, 0.13),
    ("speech_eyebrow", "speech vs original eyebrow", 0.71, 0.164),
)


def utterance_correlations(root, utt_id):
    """The three first canonical correlations of one utterance, through the real feature pipeline."""
    from .. import features
    from . import open_corpus

    corpus = open_corpus(root)
    streams = features.load_streams(corpus, corpus.utterance(utt_id))
    return {
        "head_eyebrow": first_canonical_correlation(streams.head, streams.eyebrow),
        "speech_head": first_canonical_correlation(streams.speech, streams.head),
        "speech_eyebrow": first_canonical_correlation(streams.speech, streams.eyebrow),
    }


def original_row(corpus, jobs=1, dask=None):
    """``{pair: (mean, std, n_utterances)}`` averaged over speakers, plus ``per_speaker``."""
    utts = corpus.utterances()
    values = run_tasks(utterance_correlations, [(corpus.root, u.id) for u in utts], jobs=jobs, dask=dask,
                       desc="calibration CCA")
    per_speaker = {}
    for u, v in zip(utts, values):
        per_speaker.setdefault(u.speaker, []).append(v)
    row = {}
    for key, *_ in PAIRS:
        means = [np.mean([v[key] for v in vs]) for vs in per_speaker.values()]
        stds = [np.std([v[key] for v in vs]) for vs in per_speaker.values()]
        row[key] = (float(np.mean(means)), float(np.mean(stds)), len(utts))
    row["per_speaker"] = {s: {key: float(np.mean([v[key] for v in vs])) for key, *_ in PAIRS}
                          for s, vs in sorted(per_speaker.items())}
    return row


def format_table(row, label, markdown=False):
    """The Original row beside IEMOCAP's targets, as plain text or a Markdown table."""
    lines = []
    head = ("pair", f"{label}", "IEMOCAP (paper, Table I)")
    body = [(title, f"{row[key][0]:.2f} ({row[key][1]:.3f})", f"{mean:.2f} ({std:.3f})")
            for key, title, mean, std in PAIRS]
    if markdown:
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|---|---|---|")
        lines += ["| " + " | ".join(r) + " |" for r in body]
    else:
        widths = [max(len(r[i]) for r in [head] + body) for i in range(3)]
        for r in [head] + body:
            lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)))
    return "\n".join(lines)


def per_speaker_table(row):
    """Markdown table of the per-speaker means."""
    lines = ["| speaker | " + " | ".join(title for _, title, *_ in PAIRS) + " |",
             "|---|" + "---|" * len(PAIRS)]
    for speaker, v in row["per_speaker"].items():
        lines.append(f"| {speaker} | " + " | ".join(f"{v[key]:.2f}" for key, *_ in PAIRS) + " |")
    return "\n".join(lines)
