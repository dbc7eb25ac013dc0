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
import weakref
from collections.abc import MutableMapping
from typing import Any

from django.template import engines
from django.templatetags.static import static
from django.utils.html import format_html, json_script
from django.utils.safestring import SafeString
from django.utils.translation import get_language, gettext, pgettext, trim_whitespace
from jinja2 import Environment, Template, TemplateSyntaxError, nodes
from jinja2.ext import Extension
from markupsafe import Markup

from vpl.csrf_token import csrf_input

from .i18n import study_text, trial_script_texts


class DjangoTranslationTags(Extension):
    """``trans`` and ``blocktrans`` as Django's i18n library writes them (the forms the trial pages use:
    no plural, no ``asvar``), translated when the template is compiled: into the language active then,
    which is the language the template is cached for (TranslatedEnvironment). A page then looks nothing
    up: a lookup per message, each asking Django for the active language, was a third of a trial page's
    rendering (bench/README.md). Each tag's Output node keeps ``translation = (context, message)``."""

    tags = {"trans", "blocktrans"}

    def parse(self, parser):
        token = next(parser.stream)
        if token.value == "trans":
            message = parser.stream.expect("string").value
            context = parser.stream.expect("string").value if parser.stream.skip_if("name:context") else None
            return self._output(message, context, nodes.TemplateData(_translate(message, context)), token.lineno)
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
        # every placeholder is %(name)s, so escaping each value and formatting the plain text is what
        # Markup's % does, without its per-value wrappers (a page formats nine of these)
        mapping = nodes.Dict([nodes.Pair(nodes.Const(n), nodes.Filter(values.get(n) or nodes.Name(n, "load"),
                                                                     "escape", [], [], None, None))
                              for n in keys])
        text = _translate(message, context)
        if not _fits(text, keys):   # as Django's blocktrans: a translation its values do not fit gives way
            text = message
        if not keys:   # Django formats even then: %% is a literal %
            return self._output(message, context, nodes.TemplateData(text % {}), token.lineno)
        # the translated text is trusted markup, the values put into it are escaped
        return self._output(message, context, nodes.MarkSafe(nodes.Mod(nodes.Const(text), mapping)), token.lineno)

    @staticmethod
    def _output(message: str, context: str | None, node: nodes.Expr, lineno: int) -> nodes.Output:
        output = nodes.Output([node], lineno=lineno)
        output.translation = (context, message)
        return output


def _translate(message: str, context: str | None) -> str:
    return pgettext(context, message) if context else gettext(message)


def _fits(text: str, names: list[str]) -> bool:
    try:
        text % dict.fromkeys(names, "")
    except (KeyError, ValueError, TypeError):
        return False
    return True


class TranslatedEnvironment(Environment):
    """Templates compiled and cached once per language (DjangoTranslationTags translates at compile time).
    Templates a page extends or imports are loaded while it renders, so in the same language."""

    def _load_template(self, name: str, globals: MutableMapping[str, Any] | None) -> Template:
        # Jinja2 3.1's own, with the active language in the cache key
        if self.loader is None:
            raise TypeError("no loader for this environment specified")
        cache_key = (weakref.ref(self.loader), name, get_language())
        template = self.cache.get(cache_key) if self.cache is not None else None
        if template is not None and (not self.auto_reload or template.is_up_to_date):
            if globals:
                template.globals.update(globals)
            return template
        template = self.loader.load(self, name, self.make_globals(globals))
        if self.cache is not None:
            self.cache[cache_key] = template
        return template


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


@functools.lru_cache(maxsize=256)
def static_url(path: str) -> str:
    """Django's ``static``, once per path and process: a file's URL does not change while a process runs
    (a manifest storage reads its manifest once), and finding it cost 25 us a page."""
    return static(path)


def environment(**options) -> Environment:
    """The Environment Django's Jinja2 backend builds (settings.TEMPLATES names this)."""
    env = TranslatedEnvironment(extensions=[DjangoTranslationTags], **options)
    # csrf_field(request): Django's csrf_input with one random read instead of 32 (vpl/csrf_token.py)
    env.globals.update(static=static_url, get_language=get_language, stimulus_element=stimulus_element,
                       csrf_field=csrf_input,
                       trial_foot=trial_foot, trial_texts=lambda: json_script(trial_script_texts(), "trial-text"))
    env.filters["studytext"] = study_text
    return env
