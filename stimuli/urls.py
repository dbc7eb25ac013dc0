from django.urls import path

from . import views

urlpatterns = [
    path("m/<str:stimulus_id>.mp4", views.stimulus_media, name="stimulus_media"),
]
