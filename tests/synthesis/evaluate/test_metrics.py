import math

import numpy as np
import pytest

from synthesis.evaluate.metrics import original_metrics, summarize, synthesis_metrics


def streams(seed, T=400):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(T, 6)), rng.normal(size=(T, 3)), rng.normal(size=(T, 6))


def test_each_metric_pairs_the_right_streams():
    rng = np.random.default_rng(0)
    speech, head, eyebrow = streams(1)
    synth_head = head @ rng.normal(size=(3, 3)) + 2.0        # an affine copy of the original head
    synth_eyebrow = rng.normal(size=(400, 6))                  # unrelated to everything
    speech = speech.copy()
    speech[:, :3] = synth_head @ rng.normal(size=(3, 3))       # speech spans the synthesised head
    m = synthesis_metrics(speech, head, eyebrow, synth_head, synth_eyebrow)
    assert m["cca_h"] == pytest.approx(1.0)
    assert m["cca_hs"] == pytest.approx(1.0)
    # unrelated 400-frame Gaussian streams: first canonical correlation of order sqrt(18/400)
    for name in ("cca_he", "cca_e", "cca_es"):
        assert m[name] < 0.35, name

    synth_eyebrow = eyebrow[:, ::-1] * 3.0
    m = synthesis_metrics(speech, head, eyebrow, synth_head, synth_eyebrow)
    assert m["cca_e"] == pytest.approx(1.0)
    assert m["cca_he"] < 0.35 and m["cca_es"] < 0.35


def test_one_stream_models_drop_the_other_metrics():
    speech, head, eyebrow = streams(2)
    m = synthesis_metrics(speech, head, eyebrow, head, None)
    assert set(m) == {"cca_h", "cca_hs"}
    assert m["cca_h"] == pytest.approx(1.0)


def test_original_row():
    speech, head, eyebrow = streams(3)
    eyebrow = eyebrow.copy()
    eyebrow[:, 0] = head[:, 1]
    m = original_metrics(speech, head, eyebrow)
    assert set(m) == {"cca_he", "cca_hs", "cca_es"}
    assert m["cca_he"] == pytest.approx(1.0)
    assert m["cca_hs"] < 0.35


def test_summarize_averages_speaker_means_and_stds():
    rows = [
        {"speaker": "A", "cca_he": 0.5, "cca_h": 0.2},
        {"speaker": "A", "cca_he": 0.7, "cca_h": math.nan},
        {"speaker": "B", "cca_he": 0.9, "cca_h": 0.4},
    ]
    s = summarize(rows)
    # speaker A: mean 0.6, std 0.1; speaker B: mean 0.9, std 0 -> 0.75 (0.05), not the pooled 0.7
    assert s["cca_he"]["mean"] == pytest.approx(0.75)
    assert s["cca_he"]["std"] == pytest.approx(0.05)
    assert s["cca_he"]["n_utterances"] == 3 and s["cca_he"]["n_groups"] == 2
    assert s["cca_h"]["mean"] == pytest.approx(0.3)
    assert s["cca_h"]["n_undefined"] == 1
    assert "cca_e" not in s
