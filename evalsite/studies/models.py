"""Studies, raters, their fixed trial lists and their answers.

A rater's whole trial list is written when the rater starts, so resume, audit and export replay
exactly what the rater saw. Answers are unique per trial and per idempotency key, so a retried or
repeated submit can never store a second answer.
"""
from django.core.exceptions import ValidationError
from django.db import models
from django.utils import timezone

from vpl.ids import opaque_id

# The kinds themselves are plug-ins (evalsite/studies/kinds); these two names stay for callers.
RATING = "rating"
PREFERENCE = "preference"

# Rater states, in the order a rater goes through them.
CONSENT, INSTRUCTIONS, TRIALS, BREAK, DONE, ENDED = "consent", "instructions", "trials", "break", "done", "ended"
PRE_QUESTIONS, POST_QUESTIONS = "pre", "post"
STATES = [
    (CONSENT, "Consent"),
    (PRE_QUESTIONS, "Questionnaire before the trials"),
    (INSTRUCTIONS, "Instructions"),
    (TRIALS, "Trials"),
    (BREAK, "Break"),
    (POST_QUESTIONS, "Questionnaire after the trials"),
    (DONE, "Completed"),
    (ENDED, "Ended early (screened out: attention checks or videos that do not play)"),
]

INSTRUCTED, REPEAT = "instructed", "repeat"
ATTENTION_CHECKS = [("", "None"), (INSTRUCTED, "Instructed response"), (REPEAT, "Repeated stimulus")]

LEFT, RIGHT, NONE = "left", "right", "none"


class Study(models.Model):
    """A study of one kind over one stimulus set, as its study file describes it (``studyfile.py``).

    ``config`` holds every option the kind declares (design, questionnaires, recruitment), ``texts`` the
    Markdown consent and instructions (a text or a {language: text} map).
    """

    slug = models.SlugField(unique=True)
    title = models.CharField(max_length=200)
    kind = models.CharField(max_length=16, help_text="a study kind: a module of evalsite/studies/kinds")
    stimulus_set = models.ForeignKey("stimuli.StimulusSet", on_delete=models.PROTECT, related_name="studies")
    # The public link carries this opaque code, not the slug, so raters learn nothing from the URL.
    code = models.CharField(max_length=32, unique=True, default=opaque_id, editable=False)
    completion_code = models.CharField(max_length=32, default=opaque_id)
    seed = models.BigIntegerField(default=0)
    config = models.JSONField(default=dict, blank=True)
    texts = models.JSONField(default=dict, blank=True)
    active = models.BooleanField(default=True)
    created = models.DateTimeField(auto_now_add=True)

    class Meta:
        verbose_name_plural = "studies"
        ordering = ["slug"]

    def __str__(self):
        return self.slug

    def clean(self):
        from .kinds import get_kind
        from .recruitment import check_recruitment

        try:
            kind = get_kind(self.kind)
        except ValueError as error:
            raise ValidationError({"kind": str(error)}) from None
        try:
            check_recruitment(kind.full_config(self.config), self.completion_code)
        except (ValueError, TypeError) as error:
            raise ValidationError({"config": str(error)}) from None


class StudyFileVersion(models.Model):
    """Each study file loaded into a study: its text, its design hash and when, so changes are versioned."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="file_versions")
    number = models.PositiveIntegerField()
    text = models.TextField()
    design_hash = models.CharField(max_length=64)
    file_hash = models.CharField(max_length=64, help_text="SHA-256 of the text")
    created = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["study", "number"], name="unique_file_version")]
        ordering = ["study", "number"]

    def __str__(self):
        return f"{self.study.slug} v{self.number}"


class Invite(models.Model):
    """A one-person entry token for studies run without a recruitment platform."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="invites")
    token = models.CharField(max_length=32, unique=True, default=opaque_id, editable=False)
    note = models.CharField(max_length=200, blank=True)
    created = models.DateTimeField(auto_now_add=True)

    def __str__(self):
        return self.token


class Rater(models.Model):
    """One participant in one study. ``token`` is the rater's secret: it is the only id in rater URLs."""

    study = models.ForeignKey(Study, on_delete=models.PROTECT, related_name="raters")
    token = models.CharField(max_length=32, unique=True, default=opaque_id, editable=False)
    # PROLIFIC_PID, or "invite:<token>": what makes a returning rater the same rater.
    external_id = models.CharField(max_length=128)
    platform_study_id = models.CharField(max_length=128, blank=True)
    platform_session_id = models.CharField(max_length=128, blank=True)
    index = models.PositiveIntegerField(help_text="order of arrival; drives left/right counterbalancing")
    seed = models.BigIntegerField()
    design_hash = models.CharField(max_length=64)
    state = models.CharField(max_length=16, choices=STATES, default=CONSENT)
    session = models.PositiveSmallIntegerField(default=1, help_text="the session the rater is in or going to")
    released = models.BooleanField(default=False, help_text="abandoned: no longer holds a quota slot")
    user_agent = models.CharField(max_length=300, blank=True)
    created = models.DateTimeField(auto_now_add=True)
    last_seen = models.DateTimeField(default=timezone.now)
    consented_at = models.DateTimeField(null=True, blank=True)
    break_started_at = models.DateTimeField(null=True, blank=True)
    finished_at = models.DateTimeField(null=True, blank=True)
    log_bytes = models.PositiveIntegerField(default=0, help_text="bytes of playback log stored for this rater")

    class Meta:
        constraints = [
            models.UniqueConstraint(fields=["study", "external_id"], name="one_rater_per_person"),
            models.UniqueConstraint(fields=["study", "index"], name="unique_rater_index"),
        ]
        ordering = ["study", "index"]

    def __str__(self):
        return f"{self.study.slug}#{self.index}"


class Trial(models.Model):
    """One planned presentation. Rating trials use ``stimulus``; preference trials ``left`` and ``right``."""

    id = models.CharField(primary_key=True, max_length=32, default=opaque_id, editable=False)
    rater = models.ForeignKey(Rater, on_delete=models.CASCADE, related_name="trials")
    session = models.PositiveSmallIntegerField(help_text="0 = practice")
    index = models.PositiveIntegerField(help_text="position in the rater's whole list")
    stimulus = models.ForeignKey("stimuli.Stimulus", null=True, blank=True, on_delete=models.PROTECT, related_name="+")
    left = models.ForeignKey("stimuli.Stimulus", null=True, blank=True, on_delete=models.PROTECT, related_name="+")
    right = models.ForeignKey("stimuli.Stimulus", null=True, blank=True, on_delete=models.PROTECT, related_name="+")
    attention_check = models.CharField(max_length=16, choices=ATTENTION_CHECKS, blank=True, default="")
    # Instructed checks: the score (rating) or side (preference) the rater was asked to give.
    instructed_score = models.FloatField(null=True, blank=True)
    instructed_side = models.CharField(max_length=8, blank=True)
    repeat_of = models.ForeignKey("self", null=True, blank=True, on_delete=models.CASCADE, related_name="repeats")
    # When the trial page was first sent: no answer can honestly come sooner than the video(s) last.
    served_at = models.DateTimeField(null=True, blank=True)
    # Multi-stimulus pages (MUSHRA): the rated stimulus ids in the order the page shows them.
    stimuli = models.JSONField(default=list, blank=True)
    # {stimulus id: StimulusAlias id} for a trial that shows its stimuli again (a repeated check): the
    # page links the aliases, so its URLs are not those of the trial it repeats.
    media_aliases = models.JSONField(default=dict, blank=True)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["rater", "index"], name="unique_trial_position")]
        ordering = ["rater", "index"]

    @property
    def practice(self):
        return self.session == 0

    def __str__(self):
        return f"{self.rater}:{self.index}"


class Response(models.Model):
    """The one answer to a trial; ``key`` is the client's idempotency key for that trial attempt."""

    trial = models.OneToOneField(Trial, on_delete=models.CASCADE, related_name="response")
    key = models.UUIDField(unique=True)
    score = models.FloatField(null=True, blank=True)
    side = models.CharField(max_length=8, blank=True, help_text="left, right or none")
    playback_failed = models.BooleanField(default=False)
    played_to_end = models.BooleanField(default=False)
    response_time_ms = models.PositiveIntegerField(null=True, blank=True, help_text="from answerable to submit")
    page_time_ms = models.PositiveIntegerField(null=True, blank=True, help_text="from page load to submit")
    log = models.JSONField(default=list, blank=True)
    # Multi-stimulus pages: [{"stimulus", "score", "played"}] in the trial's page order.
    scores = models.JSONField(default=list, blank=True)
    attention_passed = models.BooleanField(null=True, blank=True)
    too_fast = models.BooleanField(
        default=False, help_text="came sooner than the video(s) last after the page was served, or the log disagrees"
    )
    created = models.DateTimeField(auto_now_add=True)

    def __str__(self):
        return f"answer to {self.trial_id}"


class EntryWindow(models.Model):
    """Study-link hits of one address in one clock minute, for the rate limit shared by all workers.

    One row per (address, minute), incremented by a single INSERT ... ON CONFLICT statement, so
    concurrent hits can never both read the same count.
    """

    address = models.GenericIPAddressField()
    minute = models.BigIntegerField(db_index=True, help_text="Unix time // 60")
    hits = models.PositiveIntegerField(default=0)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["address", "minute"], name="one_entry_window")]


class QuestionnaireAnswer(models.Model):
    """One rater's answer to one questionnaire item; a page is stored whole, once (resubmits change nothing)."""

    rater = models.ForeignKey(Rater, on_delete=models.CASCADE, related_name="questionnaire_answers")
    questionnaire = models.CharField(max_length=8, choices=[(PRE_QUESTIONS, "before"), (POST_QUESTIONS, "after")])
    question = models.CharField(max_length=40)
    position = models.PositiveSmallIntegerField()
    answer = models.TextField(blank=True, help_text="the option value(s), joined with ';', or the text typed")
    value = models.FloatField(null=True, blank=True, help_text="number and Likert items")
    created = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [models.UniqueConstraint(fields=["rater", "questionnaire", "question"],
                                               name="one_answer_per_question")]
        ordering = ["rater", "questionnaire", "position"]

    def __str__(self):
        return f"{self.rater}:{self.questionnaire}:{self.question}"
