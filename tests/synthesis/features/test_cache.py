"""The npz cache returns identical arrays on a hit and recomputes when a source or the version changes."""
import numpy as np
import pytest

from synthesis.corpus import open_corpus
from synthesis.corpus.mocap_format import read_marker_file, write_marker_file
from synthesis.features import cache
from synthesis.features.cache import corpus_cache_dir, load_or_build, load_streams

ARRAYS = ("speech", "head", "eyebrow", "faps", "mask")


@pytest.fixture
def setup(corpus_copy, tmp_path):
    corpus = open_corpus(corpus_copy)
    return corpus, corpus.utterances()[0], tmp_path / "cache"


def assert_same(a, b):
    assert a.utterance_id == b.utterance_id and a.fps == b.fps
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_hit_returns_identical_arrays(setup):
    corpus, utt, cache_dir = setup
    first, hit = load_or_build(corpus, utt, cache_dir)
    assert not hit
    second, hit = load_or_build(corpus, utt, cache_dir)
    assert hit
    assert_same(first, second)
    assert second.mask.dtype == bool
    assert (corpus_cache_dir(corpus, cache_dir) / f"{utt.id}.npz").exists()


def test_changed_motion_file_invalidates_the_entry(setup):
    corpus, utt, cache_dir = setup
    before = load_streams(corpus, utt, cache_dir)
    path = corpus.motion_path(utt, "MOCAP_rotated")
    _, times, xyz = read_marker_file(path)
    xyz[:, 37, 1] += 1.0                                   # LBRO1 one millimetre higher throughout
    write_marker_file(path, times, xyz)
    after, hit = load_or_build(corpus, utt, cache_dir)
    assert not hit
    assert not np.allclose(after.faps[:, 30], before.faps[:, 30])


def test_changed_audio_invalidates_the_entry(setup):
    corpus, utt, cache_dir = setup
    load_streams(corpus, utt, cache_dir)
    data = bytearray(utt.wav_path.read_bytes())
    data[-2:] = b"\x10\x00"
    utt.wav_path.write_bytes(bytes(data))
    assert not load_or_build(corpus, utt, cache_dir)[1]


def test_new_feature_version_invalidates_the_entry(setup, monkeypatch):
    corpus, utt, cache_dir = setup
    load_streams(corpus, utt, cache_dir)
    monkeypatch.setattr(cache, "FEATURE_VERSION", cache.FEATURE_VERSION + 1)
    assert not load_or_build(corpus, utt, cache_dir)[1]
    assert load_or_build(corpus, utt, cache_dir)[1]


def test_corrupt_entry_is_rebuilt(setup):
    corpus, utt, cache_dir = setup
    first = load_streams(corpus, utt, cache_dir)
    (corpus_cache_dir(corpus, cache_dir) / f"{utt.id}.npz").write_bytes(b"not an npz")
    again, hit = load_or_build(corpus, utt, cache_dir)
    assert not hit
    assert_same(first, again)


def test_default_cache_dir_is_under_var(setup, monkeypatch, tmp_path):
    corpus, _, _ = setup
    monkeypatch.setenv("VPL_VAR", str(tmp_path / "v"))
    assert corpus_cache_dir(corpus).parent == tmp_path / "v" / "cache"
    assert corpus_cache_dir(corpus).name.startswith(corpus.metadata["corpus_id"])


def test_a_skipped_utterance_is_cached_as_its_reason(setup, monkeypatch):
    from synthesis.features import SkippedUtterance, SkippedUtteranceWarning, load_usable_streams

    corpus, utt, cache_dir = setup
    path = corpus.motion_path(utt, "MOCAP_rotated")
    _, times, xyz = read_marker_file(path)
    xyz[:, 41] = np.nan                                   # RBRO1 never seen
    write_marker_file(path, times, xyz)
    others = corpus.utterances()[1:3]
    with pytest.warns(SkippedUtteranceWarning, match=f"skipped 1 utterance.*{path}: marker RBRO1"):
        usable = load_usable_streams(corpus, [utt] + others, cache_dir)
    assert [u.id for u, _ in usable] == [u.id for u in others]

    def no_extraction(*args):
        raise AssertionError("a cached skip must not be recomputed")

    monkeypatch.setattr(cache, "extract_streams", no_extraction)
    with pytest.raises(SkippedUtterance, match="marker RBRO1"):
        load_streams(corpus, utt, cache_dir)
