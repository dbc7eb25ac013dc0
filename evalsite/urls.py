from django.contrib import admin
from django.urls import include, path

urlpatterns = [
    path("admin/", admin.site.urls),
    path("", include("stimuli.urls")),
    path("", include("evalsite.studies.urls")),
    path("", include("evalsite.analysis.urls")),
]
