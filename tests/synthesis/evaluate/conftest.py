import pytest


@pytest.fixture(scope="session")
def feature_cache(tmp_path_factory, tiny_corpus):
    """The tiny corpus's features, extracted once into a temporary cache (never the repo's var/)."""
    from synthesis.corpus import open_corpus
    from synthesis.features import load_streams

    cache = tmp_path_factory.mktemp("features")
    corpus = open_corpus(tiny_corpus)
    for utt in corpus.utterances():
        load_streams(corpus, utt, cache)
    return cache
