import os

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import pytest


@pytest.fixture(scope="session")
def tiny_corpus(tmp_path_factory):
    """A small synthetic corpus (2 speakers, a session's female and male), generated once per test worker."""
    from synthesis.corpus.synthetic import synthesize

    return synthesize(tmp_path_factory.mktemp("corpus"), seed=7, speakers=2, utterances_per_speaker=12)
