"""Staff-only pages: the study list, the live dashboard and the raw-trial export."""
from django.http import Http404, HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, render
from django.urls import reverse

from evalsite.lib import staff_required

from .dashboard import study_summary
from .export import study_frame
from .models import Study
from .recruitment import approvals_frame
from .studyfile import study_design_hash

# (RFC 4180 leaves a CSV's charset to the header; without it, some spreadsheets guess a legacy code page)
CSV_TYPE = "text/csv; charset=utf-8"
EXPORT_FORMATS = {"csv": CSV_TYPE, "json": "application/json"}


@staff_required
def study_list(request):
    studies = Study.objects.select_related("stimulus_set").all()
    links = [(s, request.build_absolute_uri(reverse("study_entry", args=[s.code]))) for s in studies]
    return render(request, "studies/study_list.html", {"links": links})


@staff_required
def dashboard(request, slug):
    study = get_object_or_404(Study, slug=slug)
    link = request.build_absolute_uri(reverse("study_entry", args=[study.code]))
    return render(request, "studies/dashboard.html", {"study": study, "summary": study_summary(study), "link": link,
                                                      "design_hash": study_design_hash(study)})


@staff_required
def dashboard_json(request, slug):
    return JsonResponse(study_summary(get_object_or_404(Study, slug=slug)))


@staff_required
def export(request, slug, fmt):
    if fmt not in EXPORT_FORMATS:
        raise Http404("export formats: csv, json")
    study = get_object_or_404(Study, slug=slug)
    frame = study_frame(study, with_playback=True)
    body = frame.to_csv(index=False) if fmt == "csv" else frame.to_json(orient="records", indent=1)
    response = HttpResponse(body, content_type=EXPORT_FORMATS[fmt])
    response["Content-Disposition"] = f'attachment; filename="{study.slug}.{fmt}"'
    return response


@staff_required
def questionnaires(request, slug):
    """The questionnaire answers: one row per rater and question (the questionnaire frame)."""
    from .export import questionnaire_frame

    study = get_object_or_404(Study, slug=slug)
    response = HttpResponse(questionnaire_frame(study).to_csv(index=False), content_type=CSV_TYPE)
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-questionnaires.csv"'
    return response


@staff_required
def approvals(request, slug):
    """Completed, screened-out, abandoned and in-progress raters with their codes, for paying them."""
    study = get_object_or_404(Study, slug=slug)
    response = HttpResponse(approvals_frame(study).to_csv(index=False), content_type=CSV_TYPE)
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-approvals.csv"'
    return response
