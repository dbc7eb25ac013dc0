"""Storing one answer exactly once: validation, idempotency and the attention-check verdict."""
import json
import math
import uuid

from django.db import IntegrityError, transaction
from django.utils import timezone

from vpl.model_rows import insert_and_update

from .assignment import RaterTrials, StudyFull, rater_with_trial, reclaim_slot, study_config
from .kinds import get_kind
from .models import BREAK, DONE, ENDED, REPEAT, TRIALS, Response
from .questionnaires import finished_state

MAX_LOG_EVENTS = 500
MAX_RESPONSE_TIME_MS = 24 * 3600 * 1000
# A log event is one flat JSON object of short scalars (the trial page's events are ~50 bytes), so no
# nesting reaches the database and an answer's log stays small whatever a client sends.
MAX_EVENT_KEYS = 12
MAX_EVENT_KEY_CHARS = 32
MAX_EVENT_STRING_CHARS = 200
MAX_EVENT_BYTES = 512
MAX_LOG_BYTES = 48 * 1024
# Past this many log bytes stored for one rater, further answers are stored with their log replaced
# by one "log_dropped" event: the answer is never lost, the log is not allowed to grow the database.
MAX_RATER_LOG_BYTES = 2 * 1024 * 1024
# Events that show the rater tried to play, or the browser reported trouble: a "does not play" report
# without one of them is refused.
PLAYBACK_TROUBLE = {"play", "error", "stalled", "waiting", "play_rejected"}
ANSWERED_ELSEWHERE = "this trial was already answered"


class AnswerError(Exception):
    """A refused answer; ``status`` is the HTTP status to send with ``str(self)``."""

    def __init__(self, status, message, reason=""):
        super().__init__(message)
        self.status = status
        self.reason = reason  # a stable word the trial page acts on, e.g. "answered_elsewhere"


def _milliseconds(payload, name):
    value = payload.get(name)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= MAX_RESPONSE_TIME_MS:
        raise AnswerError(400, f"{name}: must be a number of milliseconds in 0..{MAX_RESPONSE_TIME_MS}")
    if isinstance(value, float) and not value.is_integer():
        # the pages send whole milliseconds (Math.round); a fraction was cut off silently before
        raise AnswerError(400, f"{name}: must be a whole number of milliseconds, got {value!r}")
    return int(value)


def _scalar_ok(value):
    if value is None or isinstance(value, bool):
        return True
    if isinstance(value, int):
        return abs(value) <= MAX_RESPONSE_TIME_MS * 1000
    if isinstance(value, float):
        return math.isfinite(value) and abs(value) <= MAX_RESPONSE_TIME_MS * 1000
    return isinstance(value, str) and len(value) <= MAX_EVENT_STRING_CHARS and _storable(value)


def _storable(text):
    """PostgreSQL's jsonb takes neither NUL nor a lone surrogate (JSON's "\\ud800", which is no character)."""
    if "\x00" in text:
        return False
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _clean_log(log):
    """The playback log as sent, or AnswerError(400) naming the first bad event."""
    if not isinstance(log, list) or len(log) > MAX_LOG_EVENTS:
        raise AnswerError(400, f"log: must be a list of at most {MAX_LOG_EVENTS} events")
    total = 0
    for i, event in enumerate(log):
        if not isinstance(event, dict) or len(event) > MAX_EVENT_KEYS:
            raise AnswerError(400, f"log[{i}]: must be an object of at most {MAX_EVENT_KEYS} fields")
        for name, value in event.items():
            # PostgreSQL's jsonb cannot store NUL characters, in keys or values.
            if len(name) > MAX_EVENT_KEY_CHARS or not _storable(name) or not _scalar_ok(value):
                shown = name[:MAX_EVENT_KEY_CHARS].encode("utf-8", "backslashreplace").decode("utf-8")
                raise AnswerError(400, f"log[{i}].{shown}: must be a short string, a number or true/false, "
                                       "without NUL characters or lone surrogates")
        size = len(json.dumps(event))
        if size > MAX_EVENT_BYTES:
            raise AnswerError(400, f"log[{i}]: {size} bytes, at most {MAX_EVENT_BYTES} allowed per event")
        total += size
    if total > MAX_LOG_BYTES:
        raise AnswerError(400, f"log: {total} bytes, at most {MAX_LOG_BYTES} allowed per answer")
    return log


def _clean(trial, payload, config, kind):
    """The Response fields from a client payload, or AnswerError(400) naming the bad field."""
    if not isinstance(payload, dict):
        raise AnswerError(400, "the body must be a JSON object")
    try:
        key = uuid.UUID(str(payload.get("key", "")))
    except ValueError:
        raise AnswerError(400, "key: a UUID idempotency key is required") from None
    failed = payload.get("playback_failed", False)
    if not isinstance(failed, bool):
        raise AnswerError(400, "playback_failed: must be true or false")
    played = payload.get("played_to_end", False)
    if not isinstance(played, bool):
        raise AnswerError(400, "played_to_end: must be true or false")
    times = {name: _milliseconds(payload, name) for name in ("response_time_ms", "page_time_ms")}
    log = _clean_log(payload.get("log", []))
    fields = {"key": key, "playback_failed": failed, "played_to_end": played, "log": log, **times}
    if failed:
        if not any(event.get("type") in PLAYBACK_TROUBLE for event in log):
            raise AnswerError(400, "playback_failed: only after Play was pressed or the video reported an error")
        return fields
    if not played:
        raise AnswerError(400, "played_to_end: the video must be played to the end before answering")
    try:
        fields.update(kind.clean_answer(trial, payload, config))
    except ValueError as error:
        raise AnswerError(400, str(error)) from None
    return fields


def _attention_verdict(trial, fields, config, kind):
    if not trial.attention_check:
        return None
    if fields["playback_failed"]:
        return False  # otherwise "video does not play" would skip every check unjudged
    first = None
    if trial.attention_check == REPEAT:
        if not trial.repeat_of_id:
            return None
        first = Response.objects.filter(trial_id=trial.repeat_of_id, playback_failed=False).first()
        if first is None:
            return None
    return kind.attention_verdict(trial, fields, first, config)


def response_json(response):
    return {"ok": True, "trial": response.trial_id, "key": str(response.key), "score": response.score,
            "side": response.side, "playback_failed": response.playback_failed}


# What a retry may change without being another answer: its log and timings (a resend carries the same
# payload, but a page reloaded with its key kept may time the same choice differently).
RETRY_MAY_DIFFER = ("key", "log", "response_time_ms", "page_time_ms", "played_to_end")


def _stored_reply(stored, payload, trial, config, kind):
    """The reply to an answer for a trial already answered: the stored answer when the payload is a retry of
    it (the same key and the same answer), else 409 answered_elsewhere. A second tab holding the same key
    (a duplicated tab copies sessionStorage) with another answer was told 200 while its answer was dropped.
    A malformed retry is refused as any answer is (400)."""
    if not _same_key(stored, payload):
        raise AnswerError(409, ANSWERED_ELSEWHERE, "answered_elsewhere")
    fields = _clean(trial, payload, config, kind)
    if any(getattr(stored, name) != value for name, value in fields.items() if name not in RETRY_MAY_DIFFER):
        raise AnswerError(409, "this trial was answered with this key but another answer: "
                               "that first answer is the one kept", "answered_elsewhere")
    return 200, response_json(stored)


def _same_key(stored, payload):
    """Whether ``payload`` is a retry of the stored answer: the same key, however the UUID is spelled
    (upper case, braces, urn:uuid:, as _clean accepts it)."""
    try:
        return isinstance(payload, dict) and uuid.UUID(str(payload.get("key", ""))) == stored.key
    except ValueError:
        return False


class _Released(Exception):
    """The rater was released as abandoned: it takes its slot back (reclaim_slot) before its answer counts."""

    def __init__(self, rater):
        self.rater = rater


def submit(rater_token, trial_id, payload):
    """Store the answer once and advance the rater; returns (status, body) for the JSON reply."""
    try:
        try:
            return _submit(rater_token, trial_id, payload)
        except _Released as released:
            # Outside the answer's transaction: reclaim_slot locks the study row, which admit locks before
            # any rater's, so the two never wait on each other in opposite orders.
            try:
                reclaim_slot(released.rater)
            except StudyFull:
                raise AnswerError(409, "this rater's place was given to another participant after a long "
                                       "silence, and the study is full", "study_full") from None
            return _submit(rater_token, trial_id, payload)
    except IntegrityError:
        # A concurrent request with this trial or key committed first: answer from what it stored.
        stored = Response.objects.filter(trial_id=trial_id, trial__rater__token=rater_token) \
            .select_related("trial__rater__study").first()
        if stored is None:
            raise AnswerError(409, "this idempotency key was already used for another trial") from None
        study = stored.trial.rater.study
        return _stored_reply(stored, payload, stored.trial, study_config(study), get_kind(study.kind))


def _submit(rater_token, trial_id, payload):
    # Three statements, two on PostgreSQL: lock and read the rater with the answered trial (with its
    # stimuli's durations, which judge too-fast answers) and its trial list (assignment.rater_with_trial;
    # the list is read again when a concurrent answer may be missing from it), then insert the answer and
    # update the rater (one statement on PostgreSQL; vpl/model_rows.py). The lock covers the rater's row
    # only (FOR UPDATE OF the rater): the study row it joins is shared by every rater of it.
    with transaction.atomic():
        rater, answered, listed = rater_with_trial(rater_token, trial_id)
        trials = RaterTrials(rater, [answered] if answered else (), listed) if rater else None
        position = trials.position(trial_id) if trials else None
        if position is None:
            raise AnswerError(404, "no such trial for this rater")
        # (the trial's row came with the rater: no statement of its own)
        trial = trials.with_stimuli(position)
        config, kind = study_config(rater.study), get_kind(rater.study.kind)
        if trials.answered(position):
            return _stored_reply(Response.objects.get(trial_id=trial_id), payload, trial, config, kind)
        if rater.released and rater.state not in (DONE, ENDED):
            raise _Released(rater)
        if rater.state != TRIALS:
            raise AnswerError(409, "this rater is not doing trials now")
        if trials.next_position() != position:
            raise AnswerError(409, "trials must be answered in order; reload the page")
        fields = _clean(trial, payload, config, kind)
        now = timezone.now()
        if not fields["playback_failed"]:
            problem = too_fast(trial, kind, fields["log"], config, now)
            if problem and config["too_fast"] == "refuse":
                raise AnswerError(400, f"{problem}: please watch the video to the end before answering")
            fields["too_fast"] = bool(problem)
        fields["log"] = _capped_log(rater, fields["log"])
        fields["attention_passed"] = _attention_verdict(trial, fields, config, kind)
        response = Response(trial=trial, **fields)
        trials.mark_answered(position, response)
        insert_and_update(response, rater, _advance(rater, config, now, fields["playback_failed"], trials))
        return 201, response_json(response)


def too_fast(trial, kind, log, config, now):
    """Why this answer came sooner than watching the trial's video(s) takes, or "" when it did not.

    The server's own clock decides first: the page was served at ``trial.served_at``, and what the kind
    says must be watched (``StudyKind.listening``: by default every video to its end, one at a time, since
    playing one pauses the others) takes at least the sum of its durations. The client's log must then
    agree, video by video.
    """
    tolerance = float(config["timing_tolerance_ms"]) / 1000
    needs = kind.listening(trial)
    needed = sum(seconds for _, seconds, _ in needs)
    if trial.served_at is None or (now - trial.served_at).total_seconds() < needed - tolerance:
        return "the answer came sooner after the page was served than the video lasts"
    for label, seconds, rule in needs:
        times = {"play": [], "ended": [], "heard": []}
        for event in log:
            t = event.get("t")
            if event.get("type") in times and event.get("video") == label and type(t) in (int, float):
                times[event["type"]].append(t)
        if rule == "heard":
            ok = bool(times["heard"])
        else:
            ok = bool(times["play"] and times["ended"]) and \
                max(times["ended"]) - min(times["play"]) >= 1000 * (seconds - tolerance)
        if not ok:
            return f"the playback log does not show video {label} played to the end"
    return ""


def _capped_log(rater, log):
    """The log to store, counted against the rater's cap; past the cap, one event saying it was dropped."""
    size = len(json.dumps(log))
    if rater.log_bytes + size > MAX_RATER_LOG_BYTES:
        log = [{"type": "log_dropped", "events": len(log), "bytes": size}]
        size = len(json.dumps(log))
    rater.log_bytes += size
    return log


def playback_screened_out(rater, config, trials=None):
    """True once the rater reported as many unplayable videos as the study allows (0: no limit)."""
    limit = int(config["max_playback_failures"])
    if not limit:
        return False
    failures = trials.playback_failures() if trials is not None else \
        rater.trials.filter(response__playback_failed=True).count()
    return failures >= limit


def _advance(rater, config, now, failed, trials):
    """After an answer (``trials`` marks it answered already): end early (screen out) on too many failed
    checks or unplayable videos, else move to the break or the end. Returns the rater's fields to update."""
    rater.last_seen = now
    limit = int(config["end_on_attention_failures"])
    if (limit and trials.attention_failures() >= limit) or (failed and playback_screened_out(rater, config, trials)):
        rater.state, rater.finished_at = ENDED, now
    elif trials.next_position() is None:
        if trials.has_session_after(rater.session):
            rater.state, rater.break_started_at = BREAK, now
        else:
            rater.state, rater.finished_at = finished_state(config, now)
    return "state", "last_seen", "break_started_at", "finished_at", "log_bytes"
