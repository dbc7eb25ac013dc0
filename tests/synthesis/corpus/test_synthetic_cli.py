"""`python -m synthesis corpus synthesize` and `corpus calibrate` end to end."""
import json
import re

from synthesis.__main__ import main


def test_synthesize_command_writes_a_labelled_corpus(tmp_path, capsys):
    out = tmp_path / "corpus"
    assert main(["corpus", "synthesize", "--out", str(out), "--seed", "5", "--speakers", "2",
                 "--utterances-per-speaker", "2"]) == 0
    meta = json.loads((out / "metadata.json").read_text())
    printed = capsys.readouterr().out
    assert f"synthetic corpus {meta['corpus_id']}" in printed and "4 utterances with motion" in printed
    assert meta["seed"] == 5 and meta["utterances_with_motion"] == 4


def test_calibrate_prints_the_original_row_beside_iemocap(tiny_corpus, tmp_path, capsys):
    md = tmp_path / "calibration.md"
    assert main(["corpus", "calibrate", "--corpus", str(tiny_corpus), "--markdown", str(md)]) == 0
    printed = capsys.readouterr().out
    meta = json.loads((tiny_corpus / "metadata.json").read_text())
    label = f"synthetic corpus {meta['corpus_id']}"
    assert label in printed and "IEMOCAP (paper, Table I)" in printed
    for title, target in (("original head vs original eyebrow", "0.89 (0.086)"),
                          ("speech vs original head", "0.78 (0.130)"),
                          ("speech vs original eyebrow", "0.71 (0.164)")):
        line = next(ln for ln in printed.splitlines() if ln.startswith(title))
        ours, paper, shuffled = re.findall(r"(\d\.\d\d) \((\d\.\d{3})\)", line)
        assert paper == tuple(target.replace("(", "").replace(")", "").split())
        assert 0.3 < float(ours[0]) <= 1.0 and 0.0 < float(shuffled[0]) < float(ours[0]) + 0.1
    text = md.read_text()
    assert label in text and "| speech vs original head |" in text and "Ses01M | 12 |" in text
