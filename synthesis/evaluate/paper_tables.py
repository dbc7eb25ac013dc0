"""Tables I-III of the paper (Section VI-B) from cached experiment tasks.

Table I: each speaker's models trained on the speaker's seeded 75% split and tested on the other 25%.
Table III: the same training splits, tested on the test splits of the other speakers, with every
speaker's features normalised by statistics of that speaker's neutral training utterances.
Table II: the learning and inference times of Table I's tasks, as measured when each task ran.
"""
import os
import platform
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from synthesis.evaluate import paper
from synthesis.evaluate.experiments import MODELS, ORIGINAL, make_config, run_configs
from synthesis.evaluate.metrics import METRIC_NAMES, summarize
from synthesis.evaluate.result_files import corpus_info, corpus_tag, header_lines, markdown_table, mean_std, metric_header, write_outputs


@dataclass
class Run:
    """What every experiment command needs; ``command`` is recorded in the outputs."""

    corpus_root: Path
    out_dir: Path
    cache_dir: Path
    seed: int = 0
    jobs: int = 1
    dask: str | None = None
    models: tuple = MODELS
    model_options: dict = field(default_factory=dict)
    smooth: bool = False
    speakers: tuple | None = None
    command: str = ""
    feature_cache: Path | None = None

    def open(self):
        """(corpus, speakers): ``speakers`` as given, or by default every speaker with utterances with motion
        (a partial copy may hold speakers who never wore the markers; each one left out is warned of)."""
        from synthesis.corpus import CorpusError, CorpusWarning, open_corpus

        corpus = open_corpus(self.corpus_root)
        unknown = sorted(set(self.speakers or ()) - set(corpus.speakers()))
        if unknown:
            raise CorpusError(f"{self.corpus_root}: no speaker {', '.join(unknown)} in the corpus "
                              f"(it has {', '.join(corpus.speakers())})")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CorpusWarning)   # (missing files are warned of when read)
            with_motion = sorted({u.speaker for u in corpus.utterances()})   # one pass over the copy
        without = [s for s in (self.speakers or corpus.speakers()) if s not in with_motion]
        if self.speakers and without:
            raise CorpusError(f"{self.corpus_root}: speaker {', '.join(without)} has no utterances with motion "
                              f"(speakers with motion: {', '.join(with_motion) or 'none'})")
        if not with_motion:
            raise CorpusError(f"{self.corpus_root}: no speaker has utterances with motion")
        if without:
            warnings.warn(f"{self.corpus_root}: speaker(s) {', '.join(without)} left out: no utterances with "
                          "motion in this copy", CorpusWarning, stacklevel=2)
        return corpus, list(self.speakers or with_motion)

    def config(self, corpus, model, train_speaker, test_speakers, **extra):
        return make_config(corpus, model, train_speaker, test_speakers, self.seed, smooth=self.smooth,
                           model_options=self.model_options, **extra)

    def results(self, configs, desc):
        return run_configs(self.corpus_root, configs, self.cache_dir, jobs=self.jobs, dask=self.dask, desc=desc,
                           feature_cache=self.feature_cache)

    def settings(self):
        return {"seed": self.seed, "models": list(self.models), "model_options": self.model_options,
                "smooth": self.smooth, "command": self.command}

    def notes(self, split):
        options = ", ".join(f"{k}={v}" for k, v in sorted(self.model_options.items())) or "the models' defaults"
        return [split, f"Seed {self.seed} (split and model initialisation); EM options: {options}",
                "Synthesised motion scored " + ("after keyframe smoothing" if self.smooth
                                                else "as the models' expected values (Eq. 15), before smoothing"),
                "Values: mean (std) over each speaker's test utterances, then averaged over speakers"]


SPLIT_I = "Speaker dependent: each speaker's seeded random 75/25 split, trained and tested on the same speaker"
SPLIT_III = ("Speaker independent: trained on each speaker's 75% split, tested on the 25% test splits of all "
             "other speakers; features normalised per speaker by its neutral training utterances")


def _dependent_configs(run, corpus, speakers, with_original=True):
    models = list(run.models) + ([ORIGINAL] if with_original else [])
    return [run.config(corpus, m, s, [s]) for m in models for s in speakers]


def _summaries(results):
    """model -> (summary over speakers, {train speaker: summary}, n_parameters, rows)."""
    by_model = {}
    for result in results:
        by_model.setdefault(result["config"]["model"], []).append(result)
    out = {}
    for model, model_results in by_model.items():
        rows = [row for r in model_results for row in r["rows"]]
        per_speaker = {r["config"]["train_speaker"]: summarize(r["rows"]) for r in model_results}
        out[model] = {"summary": summarize(rows, group_key="train_speaker"), "per_speaker": per_speaker,
                      "n_parameters": model_results[0]["n_parameters"],
                      "states": model_results[0]["config"]["states"], "rows": rows}
    return out


def _state_columns(model, states):
    if model == ORIGINAL:
        return ["-", "-", "-"]
    return [str(states.get("n_states", "-")), str(states.get("n_head", "-")), str(states.get("n_eyebrow", "-"))]


def _metric_rows(summaries, models, paper_table, with_states):
    ours, theirs, csv_rows = [], [], []
    for model in models:
        entry = summaries[model]
        label = paper.MODEL_LABELS[model]
        prefix = [str(entry["n_parameters"] or "-")] + _state_columns(model, entry["states"]) if with_states else []
        ours.append([label] + prefix + [mean_std(entry["summary"].get(m)) for m in METRIC_NAMES])
        published = paper_table[model]
        paper_prefix = ([str(published.get("n_parameters") or "-")] + published["states"].split(" / ")
                        if with_states else [])
        if with_states and model == ORIGINAL:
            paper_prefix = ["-", "-", "-", "-"]
        theirs.append([label] + paper_prefix + [mean_std(published[m]) for m in METRIC_NAMES])
        row = {"model": model, "n_parameters": entry["n_parameters"], **{f"states_{k}": v for k, v in entry["states"].items()}}
        for m in METRIC_NAMES:
            value = entry["summary"].get(m)
            row[f"{m}_mean"] = value["mean"] if value else None
            row[f"{m}_std"] = value["std"] if value else None
        csv_rows.append(row)
    return ours, theirs, csv_rows


def _write_metric_table(run, corpus, name, title, split, results, paper_table, paper_title, with_states):
    info = corpus_info(corpus)
    summaries = _summaries(results)
    models = list(run.models) + [ORIGINAL]
    ours, theirs, csv_rows = _metric_rows(summaries, models, paper_table, with_states)
    header = ["Model"] + (["Param#", "H_h&e", "H_h", "H_e"] if with_states else []) + metric_header()
    lines = header_lines(title, info, run.command, run.notes(split))
    lines += [f"## This run ({corpus_tag(info)})", ""]
    lines += markdown_table(header, ours)
    lines += ["", f"## The paper ({paper_title}, IEMOCAP)", ""]
    lines += markdown_table(header, theirs)
    for row in csv_rows:
        row.update(corpus_id=info["corpus_id"], synthetic=info["synthetic"], seed=run.seed)
    payload = {"experiment": name, "corpus": info, "settings": run.settings(), "split": split,
               "results": {m: {k: v for k, v in s.items() if k != "rows"} for m, s in summaries.items()},
               "paper": paper_table}
    label = {"corpus_id": info["corpus_id"], "synthetic": info["synthetic"]}
    utterance_rows = [{"model": m, **{k: round(v, 6) if isinstance(v, float) else v for k, v in row.items()}, **label}
                      for m in models for row in summaries[m]["rows"]]
    return write_outputs(run.out_dir, name, csv_rows, payload, lines, utterance_rows)


def table1(run: Run) -> list[Path]:
    corpus, speakers = run.open()
    results = run.results(_dependent_configs(run, corpus, speakers), "table1")
    return _write_metric_table(run, corpus, "table1", "Table I: speaker-dependent objective evaluation", SPLIT_I,
                               results, paper.TABLE1, "Table I", with_states=True)


def table3(run: Run) -> list[Path]:
    corpus, speakers = run.open()
    configs = [run.config(corpus, m, s, [t for t in speakers if t != s], normalize=True)
               for m in run.models for s in speakers]
    # the Original row is the marker data of every speaker's test split, as in Table I
    configs += [run.config(corpus, ORIGINAL, s, [s]) for s in speakers]
    results = run.results(configs, "table3")
    return _write_metric_table(run, corpus, "table3", "Table III: speaker-independent objective evaluation",
                               SPLIT_III, results, paper.TABLE3, "Table III", with_states=False)


def _timing_rows(results):
    """Per timed model (Separate's head and eyebrow apart): mean learning time per speaker model and
    mean inference time per utterance (weighted by utterance count)."""
    acc = {}
    for result in results:
        model = result["config"]["model"]
        for part, timing in result["timing"].items():
            if not isinstance(timing, dict):
                continue
            name = model if part == model else f"{model}_{part}"
            entry = acc.setdefault(name, {"learn": [], "infer_total": 0.0, "n": 0, "frames": 0})
            entry["learn"].append(timing["learn_s"])
            entry["infer_total"] += timing["inference_s_mean"] * timing["n_inferences"]
            entry["n"] += timing["n_inferences"]
            entry["frames"] += result["timing"]["frames_total"]
    rows = []
    order = list(paper.TABLE2)
    for name, e in sorted(acc.items(), key=lambda item: order.index(item[0]) if item[0] in order else len(order)):
        inference = e["infer_total"] / max(1, e["n"])
        rows.append({"model": name, "inference_s": inference, "learning_s": sum(e["learn"]) / len(e["learn"]),
                     "n_models": len(e["learn"]), "n_inferences": e["n"],
                     "mean_frames_per_utterance": e["frames"] / max(1, e["n"])})
    return rows


def table2(run: Run) -> list[Path]:
    corpus, speakers = run.open()
    results = run.results(_dependent_configs(run, corpus, speakers, with_original=False), "table2")
    info = corpus_info(corpus)
    rows = _timing_rows(results)
    machine = {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
               "cpu_count": os.cpu_count(), "jobs": run.jobs, "dask": bool(run.dask)}
    notes = run.notes(SPLIT_I)[:2] + [
        "Inference: mean seconds per test utterance; learning: mean seconds to train one speaker's model",
        f"Times were measured when each task ran (cached tasks keep their first times), BLAS on one thread, "
        f"{run.jobs} task(s) at once on {os.cpu_count()} CPU(s); the paper's ratio is paper / this run"]
    table = []
    for row in rows:
        published = paper.TABLE2.get(row["model"])
        table.append([paper.MODEL_LABELS.get(row["model"], row["model"]), f"{row['inference_s']:.4f}",
                      f"{row['learning_s']:.2f}", f"{row['mean_frames_per_utterance']:.0f}",
                      f"{published[0]:.3f}" if published else "-", f"{published[1]:.2f}" if published else "-",
                      f"{published[0] / row['inference_s']:.0f}x" if published else "-",
                      f"{published[1] / row['learning_s']:.0f}x" if published else "-"])
        row.update(corpus_id=info["corpus_id"], synthetic=info["synthetic"], seed=run.seed,
                   paper_inference_s=published[0] if published else None,
                   paper_learning_s=published[1] if published else None)
    lines = header_lines("Table II: processing time for inference and learning", info, run.command, notes)
    lines += markdown_table(["Model", "Inference (s)", "Learning (s)", "Frames/utt", "Paper inference (s)",
                             "Paper learning (s)", "Inference ratio", "Learning ratio"], table)
    payload = {"experiment": "table2", "corpus": info, "settings": run.settings(), "machine": machine,
               "results": rows, "paper": paper.TABLE2}
    return write_outputs(run.out_dir, "table2", rows, payload, lines)
