import shutil
from pathlib import Path

import pytest


@pytest.fixture
def corpus_copy(tiny_corpus, tmp_path):
    """A writable copy of the shared tiny synthetic corpus."""
    return Path(shutil.copytree(tiny_corpus, tmp_path / "corpus"))
