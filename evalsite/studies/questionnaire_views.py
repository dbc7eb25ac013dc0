"""The questionnaire pages before and after the trials: one form per page, stored once, screening applied."""
from django.db import IntegrityError, transaction
from django.shortcuts import redirect, render
from django.utils import timezone
from django.views.decorators.http import require_POST

from .assignment import study_config
from .i18n import use_study_language
from .models import DONE, ENDED, INSTRUCTIONS, POST_QUESTIONS, PRE_QUESTIONS, QuestionnaireAnswer, Rater
from .plain_sql import rater_or_404
from .questionnaires import answer_rows, build_form, items_for, screens_out


def questionnaire_page(request, rater, config, form=None, status=200):
    items = items_for(config, rater.state)
    form = form or build_form(items)
    context = {"rater": rater, "study": rater.study, "config": config, "form": form,
               "phase": rater.state, "items": items}
    return render(request, "studies/questionnaire.html", context, status=status)


def _next_state(phase):
    return INSTRUCTIONS if phase == PRE_QUESTIONS else DONE


@require_POST
def rater_questionnaire(request, token):
    rater = rater_or_404(token)
    use_study_language(rater.study)
    if rater.state not in (PRE_QUESTIONS, POST_QUESTIONS):
        return redirect("rater_home", token=rater.token)  # already stored: a resubmit changes nothing
    config = study_config(rater.study)
    items = items_for(config, rater.state)
    form = build_form(items, data=request.POST)
    if not form.is_valid():
        return questionnaire_page(request, rater, config, form=form, status=400)
    rows = answer_rows(items, form.cleaned_data)
    phase = rater.state
    try:
        with transaction.atomic():
            locked = Rater.objects.select_for_update().get(pk=rater.pk)
            if locked.state != phase:
                return redirect("rater_home", token=rater.token)
            QuestionnaireAnswer.objects.bulk_create([
                QuestionnaireAnswer(rater=locked, questionnaire=phase, question=question, position=i,
                                    answer=text, value=value)
                for i, (question, text, value) in enumerate(rows)
            ])
            now = timezone.now()
            locked.state = ENDED if screens_out(items, rows) else _next_state(phase)
            if locked.state in (DONE, ENDED):
                locked.finished_at = now
            locked.last_seen = now
            locked.save(update_fields=["state", "finished_at", "last_seen"])
    except IntegrityError:
        pass  # a concurrent submit of the same page stored it first
    return redirect("rater_home", token=rater.token)
