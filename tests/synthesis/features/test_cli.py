"""`features build` and `features summary` on the tiny synthetic corpus."""
import re
import subprocess
import sys

import numpy as np

from synthesis.__main__ import main
from synthesis.corpus import open_corpus
from synthesis.corpus.mocap_format import read_marker_file, write_marker_file


def test_build_then_summary(tiny_corpus, tmp_path, capsys):
    label = open_corpus(tiny_corpus).label
    assert main(["features", "build", "--corpus", str(tiny_corpus), "--cache", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    n = len(open_corpus(tiny_corpus).utterances())
    assert f"{label}: {n} utterances, {n} built, 0 already cached, 0 skipped, 0 failed" in out
    assert main(["features", "build", "--corpus", str(tiny_corpus), "--cache", str(tmp_path)]) == 0
    assert f"0 built, {n} already cached" in capsys.readouterr().out
    main(["features", "summary", "--corpus", str(tiny_corpus), "--cache", str(tmp_path)])
    summary = capsys.readouterr().out
    assert summary.startswith(f"Features of {label}") and label.startswith("synthetic corpus")
    assert f"{n} used, 0 skipped" in summary and "mean speech (synthetic corpus" in summary
    assert float(re.search(r"MOCAP_head: max \|difference\| (\S+) deg", summary).group(1)) < 1e-3


def test_parallel_build_skips_a_long_gap_and_reports_it(corpus_copy, tmp_path):
    corpus = open_corpus(corpus_copy)
    utt = corpus.utterances()[1]
    path = corpus.motion_path(utt, "MOCAP_rotated")
    _, times, xyz = read_marker_file(path)
    xyz[:100, 41] = np.nan                                  # RBRO1 lost for 100 frames
    write_marker_file(path, times, xyz)
    run = subprocess.run([sys.executable, "-m", "synthesis", "features", "build", "--corpus", str(corpus_copy),
                          "--cache", str(tmp_path / "c"), "--jobs", "2"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "1 skipped, 0 failed" in run.stdout
    assert f"skipped: {utt.id}: {path}: marker RBRO1 (needed for the eyebrow stream)" in run.stderr
