"""Template helper for the rater pages written as Django templates: study texts in the rater's language.
(The trial pages are Jinja2 templates; their helpers are in evalsite/studies/jinja.py.)"""
from django import template

from ..i18n import study_text

register = template.Library()


@register.filter(name="studytext")
def studytext(value):
    return study_text(value)
