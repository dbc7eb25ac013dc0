"""What raters see: entry by link, consent, instructions, trials, break and completion.

Rater URLs carry only the rater's opaque token and opaque trial and stimulus ids; nothing here
names a condition.
"""
import json
import logging
import re
from datetime import timedelta

import numpy as np
from django.http import JsonResponse
from django.shortcuts import redirect, render
from django.utils import timezone
from django.utils.translation import gettext, gettext_noop
from django.views.decorators.http import require_GET, require_POST

from vpl.ids import is_opaque_id, opaque_id
from vpl.never_cache import never_cache
from vpl.opaque_urls import reverse_opaque

from .answers import AnswerError, playback_screened_out, submit
from .assignment import (
    RaterTrials, StudyFull, admit, media_url_ids, rater_with_trial_list, reclaim_slot, study_config,
)
from .kinds import get_kind
from .models import (
    BREAK, CONSENT, DONE, ENDED, INSTRUCTIONS, POST_QUESTIONS, PRE_QUESTIONS, TRIALS, Invite, Rater, Study,
)
from .plain_sql import rater_or_404
from .questionnaire_views import questionnaire_page
from .questionnaires import items_for
from .ratelimit import allow_entry
from .studyfile import study_markdown
from .i18n import use_study_language
from .recruitment import participant_id, rater_exit

log = logging.getLogger(__name__)
PLATFORM_ID = re.compile(r"[A-Za-z0-9_.-]{1,128}")
PLATFORM_PARAMS = ("STUDY_ID", "SESSION_ID")  # PROLIFIC_PID: recruitment.participant_id
STUDY_FULL = gettext_noop("This study has all the participants it needs. Thank you for your interest.")
# The rater tokens this browser session was admitted as (its own answers' secrets, nothing more).
KNOWN_RATERS = "vpl-raters"
KEYBOARD_START_STREAM = 6  # keeps the keyboard start's draws apart from the trial list's (same seed)
MAX_KNOWN_RATERS = 20


def refuse(request, status, message):
    return render(request, "studies/refused.html", {"message": message}, status=status)


def _external_id(request, study):
    """The person behind this link hit, or (None, message) when the link cannot admit anyone."""
    for name in PLATFORM_PARAMS:
        value = request.GET.get(name, "")
        if value and not PLATFORM_ID.fullmatch(value):
            return None, gettext("%(name)s must be 1-128 letters, digits, '.', '_' or '-'") % {"name": name}
    if "invite" in request.GET:
        token = request.GET["invite"]
        invite = Invite.objects.filter(study=study, token=token).first() if is_opaque_id(token) else None
        if invite is None:
            return None, gettext("this invitation is not valid for this study")
        return f"invite:{invite.token}", None
    if request.GET.get("PROLIFIC_PID", "").strip():
        pid, problem = participant_id(request.GET["PROLIFIC_PID"], study_config(study)["platform"])
        return (f"prolific:{pid}", None) if pid else (None, problem)
    if study_config(study)["open_entry"]:
        # A bare link: the browser keeps its own id, so a reload resumes instead of starting over.
        key = f"open:{study.code}"
        request.session.setdefault(key, opaque_id())
        return f"open:{request.session[key]}", None
    return None, gettext("this study link needs a PROLIFIC_PID or an invite token")


@never_cache
@require_GET
def study_entry(request, code):
    study = Study.objects.filter(code=code, active=True).first()
    if study is None:
        return refuse(request, 404, gettext("There is no open study at this address."))
    use_study_language(study)
    external_id, problem = _external_id(request, study)
    if problem or not _known_resume(request, study, external_id):
        wait = allow_entry(request)
        if wait:
            response = refuse(request, 429, gettext("Too many attempts from your network. Please wait a minute and try again."))
            response["Retry-After"] = str(wait)
            return response
    if problem:
        return refuse(request, 400, gettext("This link is incomplete: %(problem)s.") % {"problem": problem})
    try:
        rater, _ = admit(
            study, external_id, request.GET.get("STUDY_ID", ""), request.GET.get("SESSION_ID", ""),
            request.META.get("HTTP_USER_AGENT", ""),
        )
    except StudyFull:
        return refuse(request, 403, gettext(STUDY_FULL))
    except ValueError as error:  # the study's design cannot be built from its stimulus set
        log.error("study %s cannot admit raters: %s", study.slug, error)
        return refuse(request, 404, gettext("This study is not open yet."))
    known = [t for t in request.session.get(KNOWN_RATERS, []) if t != rater.token][-(MAX_KNOWN_RATERS - 1):]
    request.session[KNOWN_RATERS] = known + [rater.token]
    return redirect("rater_home", token=rater.token)


def _known_resume(request, study, external_id):
    """True when this browser was already admitted as the rater this link names: a resume, not counted
    by the rate limit (a lab of raters behind one address keeps coming back)."""
    tokens = request.session.get(KNOWN_RATERS)
    if not tokens:
        return False
    return Rater.objects.filter(study=study, external_id=external_id, token__in=tokens).exists()


def _rater(token):
    rater = rater_or_404(token)
    use_study_language(rater.study)
    return rater


def keyboard_start(rater, trial, scale):
    """Where the first arrow key shows the slider's thumb on this trial: uniform over the scale, on its
    step, drawn from (rater seed, trial index) so it is reproducible and never the midpoint anchor."""
    rng = np.random.default_rng([rater.seed, trial.index, KEYBOARD_START_STREAM])
    low, high, step = float(scale["min"]), float(scale["max"]), float(scale["step"])
    return round(low + round(rng.uniform(0, high - low) / step) * step, 6)


def _trial_context(rater, trials, position, trial, config, kind):
    answered, total = trials.progress()
    urls = [reverse_opaque("stimulus_media", sid) for sid in media_url_ids(trial, kind.media(trial))]
    upcoming = trials.following(position)
    prefetch = [reverse_opaque("stimulus_media", sid)
                for sid in (media_url_ids(upcoming, kind.media(upcoming)) if upcoming else ())]
    client = {
        "trial": trial.pk,
        "answer_url": reverse_opaque("rater_answer", rater.token, trial.pk),
        "home_url": reverse_opaque("rater_home", rater.token),
    }
    scale = config.get("scale")
    if isinstance(scale, dict) and {"min", "max", "step"} <= set(scale):  # a slider trial
        client["key_start"] = keyboard_start(rater, trial, scale)
    context = kind.trial_context(trial, config, urls)
    # Audio stimuli get an <audio> player (stimulus_element, jinja.py); one item's stimuli share one media kind.
    context.setdefault("media_kind", trials.media_kind(position))
    return {
        "rater": rater, "trial": trial, "client": json.dumps(client), "prefetch": prefetch,
        "answered": answered, "total": total, "percent": round(100 * answered / total) if total else 0,
        **context,
    }


# A page view shows the rater is still there; recording that at most this often spares a write per page
# (abandonment is judged in minutes, and every submit records it as well).
SEEN_EVERY = timedelta(seconds=30)


@never_cache
@require_GET
def rater_home(request, token):
    rater, listed = rater_with_trial_list(token)   # the list rides along: a trial page's is one read less
    use_study_language(rater.study)
    now = timezone.now()
    if rater.released and rater.state not in (DONE, ENDED):
        try:
            reclaim_slot(rater)   # back after being released as abandoned: a slot again, or none left
        except StudyFull:
            return refuse(request, 403, gettext(STUDY_FULL))
    elif now - rater.last_seen >= SEEN_EVERY:
        Rater.objects.filter(pk=rater.pk).update(last_seen=now)
    config = study_config(rater.study)
    context = {"rater": rater, "study": rater.study, "config": config}
    if rater.state == CONSENT:
        return render(request, "studies/consent.html", {**context, "text_html": study_markdown(rater.study, "consent")})
    if rater.state in (PRE_QUESTIONS, POST_QUESTIONS):
        return questionnaire_page(request, rater, config)
    if rater.state == INSTRUCTIONS:
        text_html = study_markdown(rater.study, "instructions")
        return render(request, "studies/instructions.html", {**context, "text_html": text_html})
    if rater.state == BREAK:
        return render(request, "studies/break.html", {**context, "wait_minutes": _break_left(rater, config)})
    if rater.state in (DONE, ENDED):
        context["playback_screened_out"] = rater.state == ENDED and playback_screened_out(rater, config)
        return render(request, "studies/done.html", {**context, "exit": rater_exit(rater, config, rater.state == DONE)})
    trials = RaterTrials(rater, listed=listed)
    position = trials.next_position()
    trial = trials.get(position)
    if trial.served_at is None:
        trials.mark_served(trial, now)
    kind = get_kind(rater.study.kind)
    context.update(_trial_context(rater, trials, position, trial, config, kind))
    return render(request, kind.template, context, using="jinja2")   # evalsite/studies/jinja.py


def _break_left(rater, config):
    """Whole minutes the rater must still wait before the next session (0 when free to go on)."""
    ready = rater.break_started_at + timedelta(minutes=float(config["min_break_minutes"]))
    return max(0, int((ready - timezone.now()).total_seconds() + 59) // 60)


def _step(token, expected, change):
    """Apply ``change`` to the rater when in state ``expected``; always lands back on the home page."""
    rater = _rater(token)
    if rater.state == expected:
        change(rater)
        rater.last_seen = timezone.now()
        rater.save()
    return redirect("rater_home", token=rater.token)


@require_POST
def rater_consent(request, token):
    if request.POST.get("agree") != "yes":
        _rater(token)  # for its language
        return refuse(request, 400, gettext("You can take part only after agreeing to the consent form."))

    def agree(rater):
        pre = items_for(study_config(rater.study), PRE_QUESTIONS)
        rater.state, rater.consented_at = PRE_QUESTIONS if pre else INSTRUCTIONS, timezone.now()

    return _step(token, CONSENT, agree)


@require_POST
def rater_start(request, token):
    def start(rater):
        rater.state = TRIALS

    return _step(token, INSTRUCTIONS, start)


@require_POST
def rater_continue(request, token):
    rater = _rater(token)
    if rater.state == BREAK and _break_left(rater, study_config(rater.study)) > 0:
        return redirect("rater_home", token=rater.token)

    def resume(rater):
        rater.state, rater.session = TRIALS, rater.session + 1

    return _step(token, BREAK, resume)


def _refuse_constant(name):
    raise ValueError(f"{name} is not a number JSON allows")


@require_POST
def rater_answer(request, token, trial_id):
    if request.content_type != "application/json":
        return JsonResponse({"ok": False, "error": "an answer is sent as application/json"}, status=415)
    try:
        payload = json.loads(request.body or b"null", parse_constant=_refuse_constant)
    except (ValueError, UnicodeDecodeError, RecursionError):  # RecursionError: nesting thousands deep
        return JsonResponse({"ok": False, "error": "the body is not valid JSON"}, status=400)
    try:
        status, body = submit(token, trial_id, payload)
    except AnswerError as error:
        return JsonResponse({"ok": False, "error": str(error), "reason": error.reason}, status=error.status)
    return JsonResponse(body, status=status)
