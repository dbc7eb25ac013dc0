"""The registered stimulus set. Raters only ever see ``Stimulus.id``, an opaque random token."""
from django.db import models

from evalsite.lib import opaque_id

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


class Stimulus(models.Model):
    id = models.CharField(primary_key=True, max_length=32, default=opaque_id, editable=False)
    stimulus_set = models.ForeignKey(StimulusSet, on_delete=models.PROTECT, related_name="stimuli")
    # Natural key of what the video shows; unique so a resumed build never registers a duplicate.
    key = models.CharField(max_length=200)
    condition = models.CharField(max_length=16, choices=CONDITIONS)
    speaker = models.CharField(max_length=32)
    sentence = models.CharField(max_length=64)
    emotion = models.CharField(max_length=8)
    mismatched = models.BooleanField(default=False)
    training_speaker = models.CharField(max_length=32, blank=True)
    model_checksum = models.CharField(max_length=64, blank=True)
    seed = models.BigIntegerField()
    duration = models.FloatField()
    checksum = models.CharField(max_length=64)
    file_name = models.CharField(max_length=64)
    created = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["stimulus_set", "key"], name="unique_stimulus_key")]
        ordering = ["speaker", "sentence", "condition", "training_speaker"]

    def __str__(self):
        return self.id
