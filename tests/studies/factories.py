"""Stimulus sets for the studies tests: a paper-shaped fake set, optionally with real tiny MP4 files."""
import shutil
import subprocess
from pathlib import Path

from stimuli.models import CONDITIONS, Stimulus, StimulusSet

CONDITION_CODES = [code for code, _ in CONDITIONS]
EMOTIONS = ["neu", "hap", "ang", "sad", "fru"]
MINUTE_START = 29_000_000 * 60.0  # a fixed clock for the entry limit, so no test straddles a minute boundary


def paper_stimulus_dicts(speakers=5, sentences=5, mismatched=True):
    """Plain dicts shaped like the paper's set: speakers x sentences x 8 conditions + 4 mismatched each."""
    rows = []
    names = [f"Ses0{i + 1}{'F' if i % 2 == 0 else 'M'}" for i in range(speakers)]
    for speaker in names:
        for j in range(sentences):
            sentence = f"{speaker}_utt{j:02d}"
            for condition in CONDITION_CODES:
                rows.append(dict(id=f"{sentence}-{condition}", condition=condition, speaker=speaker,
                                 sentence=sentence, mismatched=False, training_speaker="", emotion=EMOTIONS[j % 5]))
        if mismatched:
            for other in names:
                if other != speaker:
                    rows.append(dict(id=f"{speaker}_utt00-mm-{other}", condition="jdbn3", speaker=speaker,
                                     sentence=f"{speaker}_utt00", mismatched=True, training_speaker=other,
                                     emotion=EMOTIONS[0]))
    return rows


def make_video(path, seconds=1):
    """A real H.264/AAC MP4: test pattern and a sine tone, tiny and quick to decode."""
    subprocess.run(
        ["ffmpeg", "-v", "error", "-y", "-f", "lavfi", "-i", f"testsrc=size=160x120:rate=25:duration={seconds}",
         "-f", "lavfi", "-i", f"sine=frequency=440:duration={seconds}", "-c:v", "libx264", "-pix_fmt", "yuv420p",
         "-preset", "ultrafast", "-c:a", "aac", "-shortest", "-movflags", "+faststart", str(path)],
        check=True,
    )
    return Path(path)


def make_stimulus_set(name="test-set", video=None, root=None, ids_from_keys=False, **shape):
    """Register a paper-shaped set; with ``video`` and ``root``, each stimulus gets its own copy of it.

    ``ids_from_keys``: stimulus ids equal to the plain dicts' ids, so seeded lists can be compared."""
    stimulus_set = StimulusSet.objects.create(name=name, corpus_id="synthetic-test", corpus_synthetic=True, seed=1)
    stimuli = []
    for row in paper_stimulus_dicts(**shape):
        stimuli.append(Stimulus(
            **({"id": row["id"]} if ids_from_keys else {}), stimulus_set=stimulus_set, key=row["id"], condition=row["condition"], speaker=row["speaker"],
            sentence=row["sentence"], emotion=row["emotion"], mismatched=row["mismatched"],
            training_speaker=row["training_speaker"], seed=1, duration=1.0, checksum="0" * 64, file_name="",
        ))
    for s in stimuli:
        s.file_name = f"{s.id}.mp4"
    Stimulus.objects.bulk_create(stimuli)
    if video is not None:
        Path(root).mkdir(parents=True, exist_ok=True)
        for s in stimuli:
            shutil.copyfile(video, Path(root) / s.file_name)
    return stimulus_set


def make_study(stimulus_set, kind="rating", slug=None, seed=3, **config):
    from evalsite.studies.models import Study

    return Study.objects.create(slug=slug or f"{kind}-study", title=f"{kind} study", kind=kind,
                                stimulus_set=stimulus_set, seed=seed, config=config)


def enter(client, study, pid="p1", **params):
    """Open the study link as PROLIFIC_PID=pid; returns the response and the rater it landed on."""
    from django.urls import reverse

    from evalsite.studies.models import Rater
    from evalsite.studies.recruitment import normalise_participant_id

    response = client.get(reverse("study_entry", args=[study.code]), {"PROLIFIC_PID": pid, **params})
    external_id = f"prolific:{normalise_participant_id(pid)}"
    return response, Rater.objects.filter(study=study, external_id=external_id).first()


def to_trials(client, rater):
    """Consent and start: the rater is then on its first trial."""
    from django.urls import reverse

    client.post(reverse("rater_consent", args=[rater.token]), {"agree": "yes"})
    client.post(reverse("rater_start", args=[rater.token]))
    rater.refresh_from_db()
    return rater


def answer(client, trial, key=None, **body):
    """POST an answer to ``trial`` as its rater; a fresh key unless given, a valid score or side by default."""
    import uuid

    from django.urls import reverse

    payload = {"key": str(key or uuid.uuid4()), "played_to_end": True, "response_time_ms": 1200}
    payload.update({"score": 2.5} if trial.stimulus_id else {"side": "left"})
    payload.update(body)
    url = reverse("rater_answer", args=[trial.rater.token, trial.pk])
    return client.post(url, payload, content_type="application/json")


MUSHRA_CONDITIONS = [
    {"name": "c_ref", "display": "Reference", "role": "reference"},
    {"name": "c_hid", "display": "Hidden reference", "role": "hidden_reference"},
    {"name": "c_anc", "display": "Low anchor", "role": "anchor"},
    {"name": "c_sysa", "display": "System A"},
    {"name": "c_sysb", "display": "System B"},
]


def make_item_set(name="items", conditions=("c_ref", "c_hid", "c_anc", "c_sysa", "c_sysb"), items=3, video=None,
                  root=None):
    """A set that is not paper-shaped: ``items`` sentences, each in every one of ``conditions``."""
    stimulus_set = StimulusSet.objects.create(name=name, corpus_id="synthetic-test", corpus_synthetic=True, seed=1)
    stimuli = [
        Stimulus(stimulus_set=stimulus_set, key=f"item{i}-{c}", condition=c, speaker="S1", sentence=f"item{i}",
                 emotion="neu", seed=1, duration=1.0, checksum=f"{i:02d}{c:>14}".replace(" ", "0") * 4,
                 file_name="")
        for i in range(items) for c in conditions
    ]
    for s in stimuli:
        s.file_name = f"{s.id}.mp4"
    Stimulus.objects.bulk_create(stimuli)
    if video is not None:
        Path(root).mkdir(parents=True, exist_ok=True)
        for s in stimuli:
            shutil.copyfile(video, Path(root) / s.file_name)
    return stimulus_set
