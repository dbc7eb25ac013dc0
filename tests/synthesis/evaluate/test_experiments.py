import json

import numpy as np
import pytest

from synthesis.corpus import open_corpus
from synthesis.evaluate import experiments
from synthesis.evaluate.experiments import ResultCache, make_config, run_configs
from synthesis.evaluate.fig6 import fig6, parse_states
from synthesis.corpus.splits import train_test_split
from synthesis.evaluate.paper_tables import Run, table1, table2, table3

FAST = {"n_iter": 3}


def make_run(corpus_root, feature_cache, tmp_path, name="a", **kw):
    settings = dict(seed=3, models=("separate", "jdbn3"), model_options=FAST, command="python -m synthesis evaluate test")
    settings.update(kw)
    return Run(corpus_root=corpus_root, out_dir=tmp_path / f"out-{name}", cache_dir=tmp_path / f"cache-{name}",
               feature_cache=feature_cache, **settings)


def test_table1_labelled_split_and_deterministic(tiny_corpus, feature_cache, tmp_path):
    run = make_run(tiny_corpus, feature_cache, tmp_path)
    paths = table1(run)
    names = sorted(p.name for p in paths)
    assert names == ["table1.csv", "table1.json", "table1.md", "table1_utterances.csv"]
    md = (run.out_dir / "table1.md").read_text()
    corpus = open_corpus(tiny_corpus)
    corpus_id = corpus.metadata["corpus_id"]
    assert md.startswith(f"# Table I: speaker-dependent objective evaluation (SYNTHETIC corpus {corpus_id})")
    assert "0.85 (0.118)" in md                     # the paper's jDBN-3 CCA_he beside ours
    payload = json.loads((run.out_dir / "table1.json").read_text())
    assert payload["corpus"]["synthetic"] is True and payload["corpus"]["corpus_id"] == corpus_id
    assert payload["results"]["separate"]["n_parameters"] == 1042
    utterances = (run.out_dir / "table1_utterances.csv").read_text().splitlines()
    assert utterances[1].endswith(f",{corpus_id},True")
    # every speaker's test split is scored, and only it
    for speaker in corpus.speakers():
        _, test = train_test_split(corpus.utterances(speaker=speaker), run.seed, speaker)
        scored = payload["results"]["jdbn3"]["per_speaker"][speaker]["cca_he"]["n_utterances"]
        assert scored == len(test)
    for metric in ("cca_he", "cca_h", "cca_e", "cca_hs", "cca_es"):
        assert 0.0 <= payload["results"]["jdbn3"]["summary"][metric]["mean"] <= 1.0
    assert set(payload["results"]["original"]["summary"]) == {"cca_he", "cca_hs", "cca_es"}

    again = make_run(tiny_corpus, feature_cache, tmp_path, name="b")
    table1(again)
    for name in names:
        assert (again.out_dir / name).read_bytes() == (run.out_dir / name).read_bytes(), name


def test_interrupted_run_resumes_from_the_cache(tiny_corpus, feature_cache, tmp_path, monkeypatch):
    run = make_run(tiny_corpus, feature_cache, tmp_path, models=("jdbn2",))
    table1(run)
    first = (run.out_dir / "table1.json").read_bytes()
    files = sorted(run.cache_dir.glob("*.json"))
    assert len(files) == 4                          # jdbn2 and original, two speakers each
    files[0].unlink()
    calls = []
    real = experiments.run_task
    monkeypatch.setattr(experiments, "run_task", lambda *a: calls.append(a) or real(*a))
    table1(run)
    assert len(calls) == 1
    assert (run.out_dir / "table1.json").read_bytes() == first


def test_cache_ignores_a_result_for_another_config(tmp_path):
    cache = ResultCache(tmp_path)
    config = {"model": "jdbn3", "keep_outputs": False, "seed": 1}
    cache.put({"config": config, "rows": []})
    assert cache.get(config) == {"config": config, "rows": []}
    other = dict(config, seed=2)
    assert cache.get(other) is None
    cache.path(other).write_text(json.dumps({"config": config, "rows": []}))   # a hash collision, say
    assert cache.get(other) is None


def test_table3_scores_the_other_speakers_normalised(tiny_corpus, feature_cache, tmp_path):
    run = make_run(tiny_corpus, feature_cache, tmp_path, models=("jdbn3",))
    table3(run)
    rows = [json.loads(p.read_text()) for p in run.cache_dir.glob("*.json")]
    model_rows = [r for r in rows if r["config"]["model"] == "jdbn3"]
    assert len(model_rows) == 2 and all(r["config"]["normalize"] for r in model_rows)
    for result in model_rows:
        assert result["rows"] and all(row["speaker"] != row["train_speaker"] for row in result["rows"])
    md = (run.out_dir / "table3.md").read_text()
    assert "SYNTHETIC corpus" in md.splitlines()[0] and "Table III" in md


def test_table2_times_separate_parts_apart(tiny_corpus, feature_cache, tmp_path):
    run = make_run(tiny_corpus, feature_cache, tmp_path, models=("separate",))
    table2(run)
    rows = json.loads((run.out_dir / "table2.json").read_text())["results"]
    assert [r["model"] for r in rows] == ["separate_head", "separate_eyebrow"]
    assert all(r["learning_s"] > 0 and r["inference_s"] > 0 and r["n_models"] == 2 for r in rows)


def test_fig6_separate_pairs_equal_training_both_parts(tiny_corpus, feature_cache, tmp_path):
    run = make_run(tiny_corpus, feature_cache, tmp_path)
    grid = {"separate_head": [2, 3], "separate_eyebrow": [3], "joint": [2, 4]}
    paths = fig6(run, speaker="Ses01F", grid=grid, models=("separate", "jdbn3"))
    assert (run.out_dir / "fig6.png").read_bytes()[:4] == b"\x89PNG" and len(paths) == 4
    payload = json.loads((run.out_dir / "fig6.json").read_text())
    points = {(p["model"], p["n_head"], p["n_eyebrow"], p["n_states"]): p for p in payload["points"]}
    # CCA_he combined from the two one-stream sweeps equals the Separate model trained whole
    corpus = open_corpus(tiny_corpus)
    whole = run_configs(tiny_corpus, [make_config(corpus, "separate", "Ses01F", ["Ses01F"], run.seed,
                                                  states={"n_head": 3, "n_eyebrow": 3}, model_options=FAST)],
                        run.cache_dir, feature_cache=feature_cache)[0]
    expected = np.mean([row["cca_he"] for row in whole["rows"]])
    assert points[("separate", 3, 3, None)]["cca_he_mean"] == pytest.approx(expected, abs=1e-12)
    # two joint states put head and eyebrow on one line through gamma: CCA_he is exactly 1
    assert points[("jdbn3", None, None, 2)]["cca_he_mean"] == pytest.approx(1.0)
    best = payload["best"]["separate"]
    assert best["cca_he_mean"] == max(p["cca_he_mean"] for p in payload["points"] if p["model"] == "separate")


def test_dask_cluster_gives_the_local_results(tiny_corpus, feature_cache, tmp_path):
    from distributed import LocalCluster

    corpus = open_corpus(tiny_corpus)
    # one task per worker, kept small: a joint model, and a one-stream model whose outputs travel back
    configs = [make_config(corpus, "jdbn2", "Ses01F", ["Ses01F"], 5, states={"n_states": 3}, model_options=FAST),
               make_config(corpus, "separate_head", "Ses01M", ["Ses01M"], 5, states={"n_head": 2},
                           model_options=FAST, keep_outputs=True)]
    local = run_configs(tiny_corpus, configs, tmp_path / "local", feature_cache=feature_cache)
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        remote = run_configs(tiny_corpus, configs, tmp_path / "dask", dask=cluster.scheduler_address,
                             feature_cache=feature_cache)
    for a, b in zip(local, remote):
        assert a["rows"] == b["rows"] and a["config"] == b["config"] and a["n_parameters"] == b["n_parameters"]
    outputs_a, outputs_b = local[-1]["outputs"], remote[-1]["outputs"]
    assert outputs_a.keys() == outputs_b.keys()
    assert all(np.array_equal(outputs_a[k], outputs_b[k]) for k in outputs_a)


def test_parse_states_and_bad_input(tiny_corpus, feature_cache, tmp_path):
    assert parse_states("2:6") == [2, 3, 4, 5, 6]
    assert parse_states("2:10:4") == [2, 6, 10]
    assert parse_states("8,4,4") == [4, 8]
    with pytest.raises(ValueError, match="'A:B'"):
        parse_states("two")
    with pytest.raises(ValueError, match="at least one"):
        parse_states("0,1")
    run = make_run(tiny_corpus, feature_cache, tmp_path, speakers=("Ses09F",))
    with pytest.raises(ValueError, match="no speaker Ses09F"):
        table1(run)


def test_a_speaker_without_motion_is_left_out_by_default_and_refused_by_name(tiny_corpus, feature_cache, tmp_path):
    """A partial copy may hold a speaker who never wore the markers: the tables leave them out (warned),
    and naming them is an error that says which speakers have motion, not EM's 'no training sequences'."""
    import shutil

    from synthesis.corpus import CorpusError, CorpusWarning

    copy = tmp_path / "corpus"
    shutil.copytree(tiny_corpus, copy)
    speakers = open_corpus(copy).speakers()
    gone = speakers[1]
    for path in copy.glob(f"Session*/sentences/MOCAP_rotated/*/{gone}_*"):   # the turns of the dialogs gone wore
        path.unlink()
    with pytest.warns(CorpusWarning, match="skipped 12 utterance"):
        assert not open_corpus(copy).utterances(gone) and open_corpus(copy).utterances(speakers[0])
    with pytest.warns(CorpusWarning, match=f"speaker\\(s\\) {gone} left out: no utterances with motion"):
        _, chosen = make_run(copy, feature_cache, tmp_path).open()
    assert chosen == [speakers[0]]
    with pytest.raises(CorpusError, match=f"speaker {gone} has no utterances with motion \\(speakers with motion: "
                                          f"{speakers[0]}\\)"):
        make_run(copy, feature_cache, tmp_path, speakers=(gone,)).open()
