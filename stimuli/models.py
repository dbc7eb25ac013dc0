"""The registered stimulus set. Raters only ever see ``Stimulus.id``, an opaque random token."""
import logging

from django.db import IntegrityError, models, transaction
from django.db.models import F
from django.utils import timezone

from vpl.ids import opaque_id

CONDITIONS = [
    ("original", "Original"),
    ("no_eyebrow", "No Eyebrow"),
    ("no_head", "No Head"),
    ("separate", "Separate"),
    ("only_head", "Only Head"),
    ("jdbn1", "jDBN-1"),
    ("jdbn2", "jDBN-2"),
    ("jdbn3", "jDBN-3"),
]


class StimulusSet(models.Model):
    """One build of the stimulus set: design, corpus and seed, so a set can be rebuilt exactly."""

    name = models.SlugField(unique=True)
    design = models.CharField(max_length=32, default="paper")
    corpus_id = models.CharField(max_length=128)
    corpus_synthetic = models.BooleanField(default=True)
    seed = models.BigIntegerField()
    config = models.JSONField(default=dict)
    created = models.DateTimeField(auto_now_add=True)

    def __str__(self):
        return self.name


AUDIO, VIDEO = "audio", "video"
MEDIA_KINDS = [(AUDIO, "Audio"), (VIDEO, "Video")]


class Stimulus(models.Model):
    """One registered media file. ``condition`` and ``item`` are plain labels (the paper's codes and
    sentences, or whatever an imported manifest says); ``attributes`` keeps the manifest's other columns.
    Everything but ``id`` is for researchers: raters only ever see the id and the media kind."""

    id = models.CharField(primary_key=True, max_length=32, default=opaque_id, editable=False)
    stimulus_set = models.ForeignKey(StimulusSet, on_delete=models.PROTECT, related_name="stimuli")
    # Natural key of what the file shows; unique so a resumed build or import never registers a duplicate.
    key = models.CharField(max_length=200)
    condition = models.CharField(max_length=64)
    # What the stimulus belongs to (sentence, prompt, utterance): every stimulus of one item is padded to
    # one byte size, so a trial's files cannot be told apart by size.
    item = models.CharField(max_length=200, blank=True, db_index=True)
    attributes = models.JSONField(default=dict, blank=True)
    media_kind = models.CharField(max_length=8, choices=MEDIA_KINDS, default=VIDEO)
    speaker = models.CharField(max_length=32, blank=True)
    sentence = models.CharField(max_length=64, blank=True)
    emotion = models.CharField(max_length=8, blank=True)
    mismatched = models.BooleanField(default=False)
    training_speaker = models.CharField(max_length=32, blank=True)
    model_checksum = models.CharField(max_length=64, blank=True)
    seed = models.BigIntegerField(null=True, blank=True)
    duration = models.FloatField()
    # sha256 of the served (stripped and padded) file: the ETag, and what a rerun verifies.
    checksum = models.CharField(max_length=64)
    # sha256 of the file as it came in (rendered or imported), so a rerun knows the source is unchanged.
    source_checksum = models.CharField(max_length=64, blank=True)
    size = models.BigIntegerField(default=0, help_text="bytes of the served file, padding included")
    file_name = models.CharField(max_length=64)
    created = models.DateTimeField(auto_now_add=True)
    # When the current file was written; a resumed regeneration skips rows rendered after it began.
    rendered = models.DateTimeField(null=True, blank=True)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["stimulus_set", "key"], name="unique_stimulus_key")]
        ordering = ["speaker", "sentence", "condition", "training_speaker"]

    def __str__(self):
        return self.id

    @property
    def url(self):
        from django.urls import reverse

        return reverse("stimulus_media", args=[self.id])


logger = logging.getLogger("stimuli")


class StimulusAlias(models.Model):
    """Another opaque id for a stimulus, given to one trial that shows it again (a repeated attention
    check): the repeat's URL and ETag then differ from those of the trial it repeats, so neither the page
    nor the browser's cache says which earlier answer to copy. Served as the stimulus itself."""

    id = models.CharField(primary_key=True, max_length=32, default=opaque_id, editable=False)
    stimulus = models.ForeignKey(Stimulus, on_delete=models.CASCADE, related_name="aliases")

    def __str__(self):
        return f"alias of {self.stimulus_id}"


class StimulusAlert(models.Model):
    """A problem with a stimulus that researchers must see (e.g. its file vanished while a study runs).

    One open alert per stimulus and kind; repeats raise its ``count`` instead of adding rows.
    """

    MISSING_FILE = "missing_file"
    KINDS = [(MISSING_FILE, "Stimulus file missing")]

    stimulus = models.ForeignKey(Stimulus, on_delete=models.CASCADE, related_name="alerts")
    kind = models.CharField(max_length=32, choices=KINDS)
    message = models.TextField()
    count = models.PositiveIntegerField(default=1)
    first_seen = models.DateTimeField(auto_now_add=True)
    last_seen = models.DateTimeField(default=timezone.now)
    resolved = models.BooleanField(default=False)

    class Meta:
        constraints = [
            models.UniqueConstraint(
                fields=["stimulus", "kind"], condition=models.Q(resolved=False), name="one_open_alert_per_kind"
            )
        ]
        ordering = ["-last_seen"]

    def __str__(self):
        return f"{self.kind} {self.stimulus_id}"

    @classmethod
    def record(cls, stimulus, kind, message):
        """Open an alert, or count one more occurrence of the open one; also log it as an error."""
        logger.error("stimulus alert %s for %s: %s", kind, stimulus.pk, message)
        for _ in range(2):  # a concurrent request may create the open alert between our two queries
            updated = cls.objects.filter(stimulus=stimulus, kind=kind, resolved=False).update(
                count=F("count") + 1, last_seen=timezone.now(), message=message
            )
            if updated:
                return
            try:
                with transaction.atomic():
                    cls.objects.create(stimulus=stimulus, kind=kind, message=message)
                return
            except IntegrityError:
                continue
