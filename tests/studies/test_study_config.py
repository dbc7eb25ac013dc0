"""study_config: a study's options checked once per process per (kind, options), and never stale."""
import pytest

from evalsite.studies import assignment
from evalsite.studies.kinds import get_kind
from evalsite.studies.models import Study


@pytest.fixture
def checks(monkeypatch):
    """How many times the rating kind checked a study's options."""
    kind = get_kind("rating")
    calls = []
    original = kind.full_config

    def counted(config):
        calls.append(dict(config))
        return original(config)

    monkeypatch.setattr(kind, "full_config", counted)
    assignment._full_config.cache_clear()
    yield calls
    assignment._full_config.cache_clear()


def test_the_same_options_are_checked_once_for_every_instance(checks):
    first = assignment.study_config(Study(kind="rating", config={"timing_tolerance_ms": 250}))
    second = assignment.study_config(Study(kind="rating", config={"timing_tolerance_ms": 250}))
    assert first == second and first["timing_tolerance_ms"] == 250
    assert len(checks) == 1


def test_changed_options_are_checked_again_and_never_answered_from_the_old_entry(checks):
    study = Study(kind="rating", config={"timing_tolerance_ms": 250})
    assert assignment.study_config(study)["timing_tolerance_ms"] == 250
    study.config["timing_tolerance_ms"] = 400   # changed in place, as an edit of the instance would
    assert assignment.study_config(study)["timing_tolerance_ms"] == 400
    other = Study(kind="rating", config={"timing_tolerance_ms": 250})
    assert assignment.study_config(other)["timing_tolerance_ms"] == 250   # the first entry was not changed
    assert len(checks) == 2


def test_bad_options_are_refused_every_time(checks):
    for _ in range(2):
        with pytest.raises(ValueError, match="no_such_option"):
            assignment.study_config(Study(kind="rating", config={"no_such_option": 1}))
    assert len(checks) == 2
