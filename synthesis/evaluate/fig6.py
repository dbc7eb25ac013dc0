"""Fig. 6: choosing each model's state counts by CCA_he on one speaker (Section VI-A).

All models are trained on the speaker's seeded 75% split and scored on its 25% test split.
The Separate head and eyebrow models are independent, so each is swept on its own (one training per
state count) and CCA_he is then computed for every (H_h, H_e) pair from their stored outputs; jDBN-1
is trained on every point of its grid; jDBN-2 and jDBN-3 sweep the one joint chain.
"""
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from synthesis.evaluate import paper
from synthesis.evaluate.cca import first_canonical_correlation
from synthesis.evaluate.result_files import corpus_info, corpus_tag, header_lines, markdown_table, write_outputs

if TYPE_CHECKING:
    from synthesis.evaluate.paper_tables import Run

DEFAULT_SPEAKER = "Ses01F"
FULL_GRID = {"separate_head": list(range(2, 21)), "separate_eyebrow": list(range(2, 21)),
             "jdbn1_head": [2, 4, 6, 8, 10, 12], "jdbn1_eyebrow": [2, 4, 6, 8, 10, 12],
             "joint": list(range(2, 21))}
QUICK_GRID = {"separate_head": [2, 4, 6, 8], "separate_eyebrow": [4, 8, 12],
              "jdbn1_head": [4, 8], "jdbn1_eyebrow": [6, 10], "joint": [2, 6, 10, 14]}
SWEEP_MODELS = ("separate", "jdbn1", "jdbn2", "jdbn3")


def parse_states(text):
    """'2:20' (inclusive), '2:20:2' or '2,4,6' -> sorted list of state counts (each at least 1)."""
    try:
        if ":" in text:
            parts = [int(p) for p in text.split(":")]
            start, stop, step = (parts + [1])[:3] if len(parts) == 2 else parts
            values = list(range(start, stop + 1, step))
        else:
            values = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise ValueError(f"state counts {text!r}: expected 'A:B', 'A:B:STEP' or 'A,B,C'") from None
    if not values or min(values) < 1:
        raise ValueError(f"state counts {text!r}: need at least one count, each 1 or more")
    return sorted(set(values))


def _configs(run, corpus, speaker, grid, models):
    cfg = {}
    if "separate" in models:
        cfg["separate_head"] = [run.config(corpus, "separate_head", speaker, [speaker], states={"n_head": h},
                                           keep_outputs=True) for h in grid["separate_head"]]
        cfg["separate_eyebrow"] = [run.config(corpus, "separate_eyebrow", speaker, [speaker],
                                              states={"n_eyebrow": e}, keep_outputs=True)
                                   for e in grid["separate_eyebrow"]]
    if "jdbn1" in models:
        cfg["jdbn1"] = [run.config(corpus, "jdbn1", speaker, [speaker], states={"n_head": h, "n_eyebrow": e})
                        for h in grid["jdbn1_head"] for e in grid["jdbn1_eyebrow"]]
    for model in ("jdbn2", "jdbn3"):
        if model in models:
            cfg[model] = [run.config(corpus, model, speaker, [speaker], states={"n_states": n})
                          for n in grid["joint"]]
    return cfg


def _mean_std(values):
    values = np.asarray([v for v in values if np.isfinite(v)], float)
    return (float(values.mean()), float(values.std())) if len(values) else (math.nan, math.nan)


def _separate_points(head_results, eyebrow_results):
    """CCA_he for every (H_h, H_e) pair from the two sweeps' stored outputs."""
    points = []
    for hr in head_results:
        for er in eyebrow_results:
            common = sorted(set(hr["outputs"]) & set(er["outputs"]))
            values = [first_canonical_correlation(hr["outputs"][u], er["outputs"][u]) for u in common]
            mean, std = _mean_std(values)
            points.append({"model": "separate", "n_head": hr["config"]["states"]["n_head"],
                           "n_eyebrow": er["config"]["states"]["n_eyebrow"], "n_states": None,
                           "cca_he_mean": mean, "cca_he_std": std, "n_utterances": len(common),
                           "n_parameters": hr["n_parameters"] + er["n_parameters"]})
    return points


def _model_points(model, results):
    points = []
    for r in results:
        mean, std = _mean_std([row["cca_he"] for row in r["rows"]])
        states = r["config"]["states"]
        points.append({"model": model, "n_head": states.get("n_head"), "n_eyebrow": states.get("n_eyebrow"),
                       "n_states": states.get("n_states"), "cca_he_mean": mean, "cca_he_std": std,
                       "n_utterances": len(r["rows"]), "n_parameters": r["n_parameters"]})
    return points


def _best(points):
    best = {}
    for p in points:
        if np.isfinite(p["cca_he_mean"]) and (p["model"] not in best or p["cca_he_mean"] > best[p["model"]]["cca_he_mean"]):
            best[p["model"]] = p
    return best


def _states_text(p):
    if p["n_states"] is not None:
        return f"H_h&e = {p['n_states']}"
    return f"H_h = {p['n_head']}, H_e = {p['n_eyebrow']}"


def fig6(run: "Run", speaker: str = DEFAULT_SPEAKER, grid: dict | None = None, models: tuple = SWEEP_MODELS,
         quick: bool = False) -> list[Path]:
    """Run the sweep and write fig6.{csv,json,md,png} to ``run.out_dir``; return the paths."""
    from synthesis.corpus import CorpusError

    corpus, _ = run.open()
    if speaker not in corpus.speakers():
        raise CorpusError(f"{run.corpus_root}: no speaker {speaker} (it has {', '.join(corpus.speakers())})")
    if not corpus.utterances(speaker):
        raise CorpusError(f"{run.corpus_root}: speaker {speaker} has no utterances with motion")
    grid = {**(QUICK_GRID if quick else FULL_GRID), **(grid or {})}
    configs = _configs(run, corpus, speaker, grid, models)
    flat = [c for group in configs.values() for c in group]
    results = iter(run.results(flat, "fig6"))
    by_group = {name: [next(results) for _ in group] for name, group in configs.items()}
    points = []
    if "separate" in models:
        points += _separate_points(by_group.pop("separate_head"), by_group.pop("separate_eyebrow"))
    for model, model_results in by_group.items():
        points += _model_points(model, model_results)
    best = _best(points)
    info = corpus_info(corpus)
    for p in points:
        p.update(corpus_id=info["corpus_id"], synthetic=info["synthetic"], speaker=speaker, seed=run.seed)
    notes = run.notes(f"Speaker {speaker}: its seeded 75/25 split; CCA_he on its test utterances")[:2]
    notes.append(f"Grid{' (quick)' if quick else ''}: " + "; ".join(f"{k} {v}" for k, v in grid.items()))
    lines = header_lines("Fig. 6: state counts chosen by CCA_he", info, run.command, notes)
    rows = [[paper.MODEL_LABELS[m], _states_text(best[m]), f"{best[m]['cca_he_mean']:.3f} ({best[m]['cca_he_std']:.3f})",
             _states_text({"n_states": None, "n_head": None, "n_eyebrow": None, **paper.FIG6_OPTIMA[m]})]
            for m in models if m in best]
    lines += markdown_table(["Model", "Best here", "CCA_he mean (std)", "Paper's choice (IEMOCAP)"], rows)
    if {"jdbn2", "jdbn3"} & set(models):
        lines += ["", "Note: a one-chain model's head (3-D) and eyebrow (6-D) are linear images of the same "
                  "state posterior, whose centred values span n - 1 dimensions; with n <= 9 states the two "
                  "spans must intersect (3 + 6 > n - 1), so CCA_he is 1 by construction there and the "
                  "choice by CCA_he favours few states."]
    lines += ["", "![Fig. 6](fig6.png)", "", "All points:", ""]
    lines += markdown_table(["Model", "States", "Param#", "CCA_he mean (std)"],
                            [[paper.MODEL_LABELS[p["model"]], _states_text(p), p["n_parameters"],
                              f"{p['cca_he_mean']:.3f} ({p['cca_he_std']:.3f})"] for p in points])
    payload = {"experiment": "fig6", "corpus": info, "speaker": speaker, "settings": run.settings(), "grid": grid,
               "quick": quick, "points": points, "best": best, "paper_optima": paper.FIG6_OPTIMA}
    paths = write_outputs(run.out_dir, "fig6", points, payload, lines)
    return paths + [plot(points, run.out_dir / "fig6.png", f"{speaker}, {corpus_tag(info)}")]


def plot(points, path, subtitle):
    """The three panels of Fig. 6: (a) Separate H_h x H_e, (b) jDBN-1 grid, (c) jDBN-2/3 curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for ax, model, title in ((axes[0], "separate", "(a) Separate"), (axes[1], "jdbn1", "(b) jDBN-1")):
        pts = [p for p in points if p["model"] == model]
        ax.set_title(title)
        if not pts:
            ax.set_axis_off()
            continue
        hs = sorted({p["n_head"] for p in pts})
        es = sorted({p["n_eyebrow"] for p in pts})
        z = np.full((len(hs), len(es)), np.nan)
        for p in pts:
            z[hs.index(p["n_head"]), es.index(p["n_eyebrow"])] = p["cca_he_mean"]
        image = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(es)), es)
        ax.set_yticks(range(len(hs)), hs)
        ax.set_xlabel("H_e states")
        ax.set_ylabel("H_h states")
        i, j = np.unravel_index(np.nanargmax(z), z.shape)
        ax.plot(j, i, "r*", markersize=12)
        fig.colorbar(image, ax=ax, label="CCA_he")
    ax = axes[2]
    ax.set_title("(c) jDBN-2, jDBN-3")
    for model in ("jdbn2", "jdbn3"):
        pts = sorted((p for p in points if p["model"] == model), key=lambda p: p["n_states"])
        if pts:
            ax.errorbar([p["n_states"] for p in pts], [p["cca_he_mean"] for p in pts],
                        yerr=[p["cca_he_std"] for p in pts], marker="o", capsize=3, label=paper.MODEL_LABELS[model])
    ax.set_xlabel("H_h&e states")
    ax.set_ylabel("CCA_he")
    ax.legend()
    fig.suptitle(f"Fig. 6: CCA_he by state count ({subtitle})")
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)
    return path
