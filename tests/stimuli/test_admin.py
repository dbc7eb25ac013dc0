"""The stimuli admin: researchers can list and open sets, stimuli and alerts; rows stay read-only."""
import pytest

from stimuli.models import Stimulus, StimulusAlert, StimulusSet

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimulus():
    stim_set = StimulusSet.objects.create(name="s", corpus_id="c", seed=1)
    return Stimulus.objects.create(stimulus_set=stim_set, key="u/original/-", condition="original", speaker="Ses01F",
                                   sentence="u", emotion="neu", seed=1, duration=1.0, checksum="0" * 64,
                                   file_name="x.mp4")


@pytest.mark.parametrize("model", ["stimulusset", "stimulus", "stimulusalert"])
def test_changelists_and_change_pages_open_for_staff(admin_client, stimulus, model):
    StimulusAlert.record(stimulus, StimulusAlert.MISSING_FILE, "gone")
    obj = {"stimulusset": stimulus.stimulus_set, "stimulus": stimulus,
           "stimulusalert": StimulusAlert.objects.get()}[model]
    assert admin_client.get(f"/admin/stimuli/{model}/").status_code == 200
    assert admin_client.get(f"/admin/stimuli/{model}/{obj.pk}/change/").status_code == 200


def test_stimulus_fields_cannot_be_edited_in_the_admin(admin_client, stimulus):
    admin_client.post(f"/admin/stimuli/stimulus/{stimulus.pk}/change/", {"condition": "jdbn3"})
    stimulus.refresh_from_db()
    assert stimulus.condition == "original"


def test_admin_needs_staff(client):
    assert client.get("/admin/stimuli/stimulus/").status_code == 302
