"""The calibration table: the paper's "Original" row of Table I computed on a corpus.

Per utterance with motion, the first canonical correlations of the marker-derived streams
(``synthesis.evaluate.metrics.original_metrics`` on ``synthesis.features.extract_streams``), then
mean and std per speaker averaged over speakers, as the paper does (Section VI-B1).
"""
from ..evaluate.metrics import original_metrics, summarize
from ..parallel import run_tasks

# Table I, row "Original", IEMOCAP (Mariooryad & Busso 2012): mean (std) over utterances.
PAIRS = (
    ("cca_he", "original head vs original eyebrow", 0.89, 0.086),
    ("cca_hs", "speech vs original head", 0.78, 0.13),
    ("cca_es", "speech vs original eyebrow", 0.71, 0.164),
)
METRICS = tuple(key for key, *_ in PAIRS)


def speaker_rows(root, speaker):
    """One row per utterance of ``speaker`` with motion: speaker, utterance and the three CCAs."""
    from ..features import extract_streams
    from . import open_corpus

    corpus = open_corpus(root)
    rows = []
    for utt in corpus.utterances(speaker):
        streams = extract_streams(corpus, utt)
        rows.append({"speaker": speaker, "utterance": utt.id,
                     **original_metrics(streams.speech, streams.head, streams.eyebrow)})
    return rows


def original_row(corpus, jobs=1, dask=None):
    """``(summary, rows)``: ``summarize`` output for the three metrics, and the per-utterance rows."""
    per_speaker = run_tasks(speaker_rows, [(corpus.root, s) for s in corpus.speakers()], jobs=jobs, dask=dask,
                            desc="calibration CCA per speaker")
    rows = [row for rows in per_speaker for row in rows]
    return summarize(rows, metrics=METRICS), rows


def format_table(summary, label, markdown=False):
    """The Original row beside IEMOCAP's targets, as aligned text or a Markdown table."""
    head = ("pair", label, "IEMOCAP (paper, Table I)")
    body = [(title, f"{summary[key]['mean']:.2f} ({summary[key]['std']:.3f})", f"{mean:.2f} ({std:.3f})")
            for key, title, mean, std in PAIRS]
    if markdown:
        rows = ["| " + " | ".join(r) + " |" for r in [head] + body]
        return "\n".join(rows[:1] + ["|---|---|---|"] + rows[1:])
    widths = [max(len(r[i]) for r in [head] + body) for i in range(3)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [head] + body)


def per_speaker_table(rows):
    """Markdown table of per-speaker means (utterance count, the three metrics)."""
    by_speaker = {}
    for row in rows:
        by_speaker.setdefault(row["speaker"], []).append(row)
    lines = ["| speaker | utterances | " + " | ".join(title for _, title, *_ in PAIRS) + " |",
             "|---|---|" + "---|" * len(PAIRS)]
    for speaker, members in sorted(by_speaker.items()):
        stats = summarize(members, metrics=METRICS)
        lines.append(f"| {speaker} | {len(members)} | "
                     + " | ".join(f"{stats[key]['mean']:.2f} ({stats[key]['std']:.3f})" for key in METRICS) + " |")
    return "\n".join(lines)
