import pytest

from .factories import MINUTE_START, make_stimulus_set, make_video


@pytest.fixture(scope="session")
def video_file(tmp_path_factory):
    return make_video(tmp_path_factory.mktemp("video") / "one.mp4")


@pytest.fixture
def small_set(db):
    """2 speakers x 2 sentences x 8 conditions + 2 mismatched: 34 stimuli, no files."""
    return make_stimulus_set("small", speakers=2, sentences=2)


@pytest.fixture
def media_set(db, settings, tmp_path, video_file):
    """2 speakers x 1 sentence with real 1 s MP4s under a throwaway STIMULI_ROOT."""
    settings.STIMULI_ROOT = tmp_path / "stimuli"
    return make_stimulus_set("media", video=video_file, root=settings.STIMULI_ROOT, speakers=2, sentences=1)


@pytest.fixture
def entry_clock(monkeypatch):
    """Pins the entry limit's clock 15 s into a minute: a test that expects a 429 must not see the count
    restart because the wall clock passed a minute boundary in the middle of it."""
    from evalsite.studies import ratelimit

    monkeypatch.setattr(ratelimit, "clock", lambda: MINUTE_START + 15)
