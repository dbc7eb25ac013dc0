"""The Jinja2 environment of the trial pages, with Django's own translation tags.

The trial pages are the one page a rater loads for every answer; under Django's template language their
rendering was about two thirds of the page's work (3,574 of 5,626 Python calls, bench/README.md), under
Jinja2, which compiles a template to Python, a fraction of that. Every other page stays a Django template.

The templates keep Django's ``{% trans "..." %}`` (with ``context "..."``) and ``{% blocktrans trimmed
with a=b %} ... {{ a }} ... {% endblocktrans %}`` syntax, parsed here into the same messages Django's tags
look up, so ``manage.py makemessages`` finds them as before (it reads those tags and nothing else, docs/
languages.md) and the catalog does not change. As in Django, the translated text is trusted markup and
the values put into it are escaped.
"""
import functools

from django.template import engines
from django.templatetags.static import static
from django.utils.html import format_html, json_script
from django.utils.safestring import SafeString
from django.utils.translation import get_language, gettext, pgettext, trim_whitespace
from jinja2 import Environment, TemplateSyntaxError, nodes
from jinja2.ext import Extension
from markupsafe import Markup

from .i18n import study_text, trial_script_texts


@functools.lru_cache(maxsize=4096)
def _catalog_text(language: str, message: str, context: str | None) -> Markup:
    # The catalogs are read once per process (translation.activate never reloads them), so a text
    # looked up once per language stays right; a page shows about twenty.
    return Markup(pgettext(context, message) if context else gettext(message))


class DjangoTranslationTags(Extension):
    """``trans`` and ``blocktrans`` as Django's i18n library writes them (the forms the trial pages use:
    no plural, no ``asvar``)."""

    tags = {"trans", "blocktrans"}

    def parse(self, parser):
        token = next(parser.stream)
        if token.value == "trans":
            message = parser.stream.expect("string").value
            context = parser.stream.expect("string").value if parser.stream.skip_if("name:context") else None
            call = self.call_method("_trans", [nodes.Const(message), nodes.Const(context)], lineno=token.lineno)
            return nodes.Output([call], lineno=token.lineno)
        trimmed, context, values = False, None, {}
        while parser.stream.current.type != "block_end":
            if parser.stream.skip_if("name:trimmed"):
                trimmed = True
            elif parser.stream.skip_if("name:context"):
                context = parser.stream.expect("string").value
            elif parser.stream.skip_if("name:with"):
                while parser.stream.current.type == "name" and parser.stream.look().type == "assign":
                    name = next(parser.stream).value
                    parser.stream.expect("assign")
                    values[name] = parser.parse_expression()
            else:
                parser.fail(f"blocktrans: unsupported option {parser.stream.current.value!r}", token.lineno,
                            TemplateSyntaxError)
        parser.stream.expect("block_end")
        parts, names = [], []
        while True:
            current = parser.stream.current
            if current.type == "data":
                parts.append(current.value.replace("%", "%%"))
                next(parser.stream)
            elif current.type == "variable_begin":
                next(parser.stream)
                name = parser.stream.expect("name").value
                parser.stream.expect("variable_end")
                parts.append(f"%({name})s")
                names.append(name)
            elif current.type == "block_begin" and parser.stream.look().test("name:endblocktrans"):
                next(parser.stream), next(parser.stream)   # the parser itself takes the closing %}
                break
            else:
                parser.fail("blocktrans: only text and {{ name }} may stand before endblocktrans", current.lineno,
                            TemplateSyntaxError)
        message = "".join(parts)
        if trimmed:
            message = trim_whitespace(message)
        keys = list(dict.fromkeys(names))
        mapping = nodes.Dict([nodes.Pair(nodes.Const(n), values.get(n) or nodes.Name(n, "load")) for n in keys])
        call = self.call_method("_blocktrans", [nodes.Const(message), mapping, nodes.Const(context)],
                                lineno=token.lineno)
        return nodes.Output([call], lineno=token.lineno)

    def _trans(self, message: str, context: str | None) -> Markup:
        return _catalog_text(get_language(), message, context)

    def _blocktrans(self, message: str, values: dict, context: str | None) -> Markup:
        """``message`` translated, its %(name)s placeholders filled with the escaped values (Django's
        blocktrans; a translation that does not fit its values falls back to the message, as there)."""
        try:
            return self._trans(message, context) % values
        except (KeyError, ValueError):
            return Markup(message) % values


def stimulus_element(video: dict, media_kind: str) -> SafeString:
    """One stimulus element: audio or video by the stimulus's media kind (the entry's own, else the
    trial's, else video)."""
    kind = video.get("kind")
    if kind == "audio" or not kind and media_kind == "audio":
        return format_html('<audio class="stimulus" src="{}" preload="auto" controlslist="nodownload noplaybackrate" '
                           'data-label="{}"></audio>', video["url"], video["label"])
    return format_html('<video class="stimulus" src="{}" preload="auto" playsinline disablepictureinpicture '
                       'controlslist="nodownload noplaybackrate" data-label="{}"></video>', video["url"], video["label"])


@functools.lru_cache(maxsize=256)
def _trial_foot(part: str, language: str, script: str) -> Markup:
    template = engines["jinja2"].env.get_template(f"studies/_trial_foot_{part}.html")
    return Markup(template.render(trial_script=script))


def trial_foot(part: str, trial_script: str = "") -> Markup:
    """The parts of every trial page's foot that depend only on the language and the page's script (the
    status line, the "does not play" dialog, the script's texts; the script tags): rendered once per
    process and language, not on every page."""
    return _trial_foot(part, get_language(), trial_script or "")


def environment(**options) -> Environment:
    """The Environment Django's Jinja2 backend builds (settings.TEMPLATES names this)."""
    env = Environment(extensions=[DjangoTranslationTags], **options)
    env.globals.update(static=static, get_language=get_language, stimulus_element=stimulus_element,
                       trial_foot=trial_foot, trial_texts=lambda: json_script(trial_script_texts(), "trial-text"))
    env.filters["studytext"] = study_text
    return env
