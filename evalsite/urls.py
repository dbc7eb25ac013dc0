from django.contrib import admin
from django.urls import include, path

from evalsite import views

urlpatterns = [
    path("admin/", admin.site.urls),
    path("health/", views.health, name="health"),
    path("", include("stimuli.urls")),
    path("", include("evalsite.studies.urls")),
    path("", include("evalsite.analysis.urls")),
]
