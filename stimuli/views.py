"""Stimulus media by opaque id, with HTTP Range support (RFC 9110) so seeking works and Safari plays.

No header names the condition or the file, or tells when it was made: no Content-Disposition, no
Last-Modified (a render or import time would say which file was made first), an ETag that is the
file's own sha256 (under an alias, a repeated trial's link to the same file, a hash of both), and the
id the rater already has. Every stimulus of one item has the same size (stimuli.register.pad_item), so
two files of a trial differ in nothing but id and ETag.
"""
import functools
import hashlib
import re

from django.conf import settings
from django.db import connection
from django.http import Http404, HttpResponse, StreamingHttpResponse
from django.views.decorators.http import require_http_methods

from vpl.model_rows import ModelColumns

from .media import mime_type
from .models import Stimulus, StimulusAlert, StimulusAlias

# At most 18 digits (below 2**63): a longer number is no real offset, and int() of thousands of
# digits raises ValueError; such a header does not match and the whole file is served (RFC 9110).
RANGE_RE = re.compile(r"bytes=(\d{0,18})-(\d{0,18})")
CHUNK = 64 * 1024


@functools.cache
def _stimulus_read() -> tuple[ModelColumns, str]:
    columns = ModelColumns(Stimulus, "s")
    return columns, f"SELECT {columns.sql} FROM {columns.table} WHERE {columns.column('id')} = %s"


@functools.cache
def _alias_read() -> str:
    columns, _ = _stimulus_read()
    quote = connection.ops.quote_name
    alias = StimulusAlias._meta
    return (f"SELECT {columns.sql} FROM {quote(alias.db_table)} a JOIN {columns.table} "
            f"ON {columns.column('id')} = a.{quote(alias.get_field('stimulus').column)} "
            f"WHERE a.{quote(alias.get_field('id').column)} = %s")


def _one_stimulus(sql: str, param: str) -> Stimulus | None:
    columns, _ = _stimulus_read()
    with connection.cursor() as cursor:
        cursor.execute(sql, [param])
        row = cursor.fetchone()
    return None if row is None else columns.build(row)


def stimulus_by_id(stimulus_id: str) -> Stimulus | None:
    """The stimulus, read in plain SQL (every media request asks: the ORM's compiling cost more than the
    read, vpl/model_rows.py)."""
    return _one_stimulus(_stimulus_read()[1], stimulus_id)


def stimulus_by_alias(alias_id: str) -> Stimulus | None:
    """The stimulus a StimulusAlias stands for (a repeated trial's link), or None."""
    return _one_stimulus(_alias_read(), alias_id)


def media_etag(stimulus: Stimulus, url_id: str) -> str:
    """The file's sha256 under its own id; under an alias, a hash of both, so that the ETag of a repeat's
    link matches no other link's (nor says it is an alias: it has the same form)."""
    if url_id == stimulus.id:
        return f'"{stimulus.checksum}"'
    return '"%s"' % hashlib.sha256(f"{url_id}:{stimulus.checksum}".encode()).hexdigest()


def media_path(stimulus):
    return settings.STIMULI_ROOT / stimulus.file_name


def parse_range(header, size):
    """Return (start, stop) for a single satisfiable byte range, None to serve the whole file, or
    "unsatisfiable". Several ranges or a malformed header are ignored (the whole file), as RFC 9110
    allows; multipart/byteranges is not worth its complexity for video players, which ask for one.
    """
    match = RANGE_RE.fullmatch(header.strip())
    if not match or match.group(1) == match.group(2) == "":
        return None
    first, last = match.groups()
    if first == "":  # suffix range: the last N bytes
        n = int(last)
        return (max(0, size - n), size) if n > 0 and size > 0 else "unsatisfiable"
    start = int(first)
    stop = size if last == "" else min(int(last) + 1, size)
    if last != "" and int(last) < start:
        return None
    return (start, stop) if start < size else "unsatisfiable"


def if_range_matches(request, etag):
    """If-Range: honour the Range only when the validator is this file's ETag. A date never matches
    (no Last-Modified is sent), so the client gets the whole file, as RFC 9110 13.1.5 says."""
    value = request.headers.get("If-Range")
    if value is None:
        return True
    return value == etag  # weak tags never match for ranges


def file_chunks(path, start, stop):
    with open(path, "rb") as f:
        f.seek(start)
        remaining = stop - start
        while remaining > 0:
            data = f.read(min(CHUNK, remaining))
            if not data:
                break
            remaining -= len(data)
            yield data


@require_http_methods(["GET", "HEAD"])
def stimulus_media(request, stimulus_id, ext=None):
    stimulus = stimulus_by_id(stimulus_id) or stimulus_by_alias(stimulus_id)
    if stimulus is None or (ext is not None and stimulus.file_name.rpartition(".")[2] != ext):
        raise Http404("no such stimulus")
    path = media_path(stimulus)
    try:
        stat = path.stat()
    except OSError as exc:
        StimulusAlert.record(stimulus, StimulusAlert.MISSING_FILE, f"{path}: {exc.strerror or exc}")
        raise Http404("no such stimulus")
    size = stat.st_size
    etag = media_etag(stimulus, stimulus_id)
    headers = {
        "Accept-Ranges": "bytes",
        "ETag": etag,
        "Cache-Control": "private, max-age=86400",
    }
    wanted = request.headers.get("Range")
    span = parse_range(wanted, size) if wanted and if_range_matches(request, etag) else None
    if span == "unsatisfiable":
        response = HttpResponse(status=416, headers={**headers, "Content-Range": f"bytes */{size}"})
        return response
    start, stop = span or (0, size)
    body = iter(()) if request.method == "HEAD" else file_chunks(path, start, stop)
    response = StreamingHttpResponse(body, status=206 if span else 200, content_type=mime_type(stimulus.file_name, stimulus.media_kind), headers=headers)
    response["Content-Length"] = str(stop - start)
    if span:
        response["Content-Range"] = f"bytes {start}-{stop - 1}/{size}"
    return response
