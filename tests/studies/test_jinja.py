"""The trial pages' Jinja2 environment (evalsite/studies/jinja.py): Django's translation tags as Django
renders them, and messages that makemessages still finds."""
import re
from pathlib import Path

import pytest
from django.template import engines
from django.template import Context, Template
from django.test import RequestFactory
from django.utils import translation
from django.utils.translation.template import templatize
from jinja2 import TemplateSyntaxError, nodes

from evalsite.studies.jinja import DjangoTranslationTags

TRIAL_TEMPLATES = sorted((Path(__file__).resolve().parents[2] / "evalsite/studies/jinja2/studies").glob("*.html"))


@pytest.fixture
def env():
    return engines["jinja2"].env


def both(source, **context):
    """(Django's rendering, ours) of one template source, in the active language."""
    django = Template("{% load i18n %}" + source).render(Context(context))
    return django, engines["jinja2"].env.from_string(source).render(**context)


@pytest.mark.parametrize("source", [
    '{% trans "Submit" %}',
    "{% trans 'not set yet' context 'slider' %}",
    '{% blocktrans trimmed with label=video.label %}Play {{ label }}{% endblocktrans %}',
    '{% blocktrans trimmed with part=trial.session %}Part {{ part }} &middot; {{ answered }} of {{ total }} done'
    '{% endblocktrans %}',
    # several lines, trimmed into one message as Django trims it
    '{% blocktrans trimmed %}\n  Attention check: on this page,\n   please choose video <b>A</b>.\n{% endblocktrans %}',
    '{% blocktrans %}100% of {{ total }}{% endblocktrans %}',   # a literal % is %% in the message
    '{% blocktrans trimmed with label=evil %}Video {{ label }}{% endblocktrans %}',
])
@pytest.mark.parametrize("language", ["en", "de"])
def test_the_tags_render_as_djangos_do(source, language):
    context = {"video": {"label": "B"}, "trial": {"session": 2}, "answered": 7, "total": 40,
               "evil": '<script>alert("x")</script>'}
    with translation.override(language):
        django, ours = both(source, **context)
    # markupsafe writes " as &#34; where Django writes &quot;: the same character to a browser
    assert ours.replace("&#34;", "&quot;").replace("&#39;", "&#x27;") == django
    assert "<script>" not in ours   # values are escaped, the translator's markup is not


def test_german_is_german():
    with translation.override("de"):
        _, ours = both('{% trans "Submit" %}|{% blocktrans trimmed with label=x %}Play {{ label }}{% endblocktrans %}',
                       x="A")
    assert ours == "Absenden|A abspielen"   # locale/de's entries for these two messages


@pytest.mark.parametrize("source, problem", [
    ("{% blocktrans count n=3 %}x{% endblocktrans %}", "unsupported option 'count'"),
    ("{% blocktrans %}{% if x %}y{% endif %}{% endblocktrans %}", "only text and {{ name }}"),
    ("{% blocktrans %}{{ a.b }}{% endblocktrans %}", "expected token 'end of print statement'"),
])
def test_forms_django_would_render_differently_are_refused(env, source, problem):
    with pytest.raises(TemplateSyntaxError, match=re.escape(problem)):
        env.from_string(source)


def looked_up(env, path):
    """The (context, message) pairs the template's translation tags translate."""
    return {output.translation for output in env.parse(path.read_text()).find_all(nodes.Output)
            if hasattr(output, "translation")}


def extracted(path):
    """The (context, message) pairs Django's makemessages takes from the file (its templatize step)."""
    code = templatize(path.read_text())
    pairs = {(None, m) for m in re.findall(r"(?<!p)gettext\(u'((?:[^'\\]|\\.)*)'\)", code)}
    pairs |= set(re.findall(r"pgettext\(u'((?:[^'\\]|\\.)*)', u'((?:[^'\\]|\\.)*)'\)", code))
    return {(c, m.replace("\\'", "'")) for c, m in pairs}


@pytest.mark.parametrize("path", TRIAL_TEMPLATES, ids=lambda p: p.name)
def test_makemessages_finds_every_message_the_trial_pages_look_up(env, path):
    ours = looked_up(env, path)
    assert ours == extracted(path)
    assert ours or path.name == "_trial_foot_scripts.html"


def test_the_extension_is_the_environments():
    assert any(isinstance(ext, DjangoTranslationTags) for ext in engines["jinja2"].env.extensions.values())


def test_a_template_is_compiled_once_per_language(env):
    name = "studies/_trial_foot_before.html"
    with translation.override("en"):
        english = env.get_template(name)
        assert env.get_template(name) is english   # cached
    with translation.override("de"):
        german = env.get_template(name)
    assert german is not english
    assert "Cancel" in english.render() and "Cancel" not in german.render()
    assert "Abbrechen" in german.render()   # locale/de's "Cancel"
    with translation.override("en"):
        assert env.get_template(name) is english


def test_a_page_and_the_templates_it_extends_and_imports_share_its_language(env):
    with translation.override("de"):
        page = env.get_template("studies/preference_trial.html").render(
            videos=[{"label": "A", "url": "/m/1"}, {"label": "B", "url": "/m/2"}], media_kind="video",
            trial={"session": 1, "practice": False}, answered=1, total=4, percent=25, prefetch=[], client="{}",
            question="", allow_none=False, request=RequestFactory().get("/"))
    assert "Absenden" in page and "A abspielen" in page   # the page's own, the macro's (imported)
    assert 'lang="de"' in page   # trial_base's block, from page.html (extended)
    assert "Submit" not in page and "Play A" not in page


def test_a_translation_its_values_do_not_fit_gives_way_to_the_message(env, monkeypatch):
    import evalsite.studies.jinja as jinja_module

    monkeypatch.setattr(jinja_module, "gettext", lambda message: "Spiele %(nummer)s")
    template = env.from_string('{% blocktrans trimmed with label=x %}Play {{ label }}{% endblocktrans %}')
    assert template.render(x="<A>") == "Play &lt;A&gt;"
    monkeypatch.setattr(jinja_module, "gettext", lambda message: "Spiele %(label)s")
    assert env.from_string('{% blocktrans trimmed with label=x %}Play {{ label }}{% endblocktrans %}').render(
        x="<A>") == "Spiele &lt;A&gt;"


def test_static_is_djangos(env):
    from django.templatetags.static import static

    assert env.from_string("{{ static('studies/studies.css') }}").render() == static("studies/studies.css")
    assert env.from_string("{{ static('studies/trial.js') }}").render() == static("studies/trial.js")


def test_a_template_loaded_with_translations_off_is_cached_apart(env, settings):
    settings.LANGUAGE_CODE = "de"
    name = "studies/_trial_foot_before.html"
    with translation.override(None):   # deactivate_all, as a @no_translations command runs
        assert translation.get_language() is None
        assert "Cancel" in env.get_template(name).render()   # untranslated, under its own key
    with translation.override("de"):
        assert "Abbrechen" in env.get_template(name).render()
