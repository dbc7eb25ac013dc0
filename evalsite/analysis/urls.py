from django.urls import path

from . import views

urlpatterns = [
    path("research/studies/<slug:slug>/report/", views.study_report, name="analysis_report"),
    path("research/studies/<slug:slug>/report/<path:name>", views.download, name="analysis_download"),
]
