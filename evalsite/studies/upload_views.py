"""Staff-only: create or update a study by uploading its study file (and a manifest with the media).

A study file with problems comes back shown with line numbers, each message under the line it
refers to. A manifest, when given, is imported into the study file's stimulus set first, through the
stimuli app's import (the same code as ``manage.py import_stimuli``).
"""
import tempfile
from pathlib import Path

from django.shortcuts import redirect, render
from django.urls import reverse
from django.utils.text import get_valid_filename

from evalsite.lib import staff_required

from .studyfile import StudyFileError, load_text, save

MAX_STUDY_FILE = 256 * 1024


def _numbered(text, problems):
    """[(line number, line, [messages])] plus the messages that have no line."""
    by_line = {}
    for p in problems:
        by_line.setdefault(p.line, []).append(f"{p.key}: {p.message}" if p.key else p.message)
    rows = [(n, line, by_line.get(n, [])) for n, line in enumerate(text.splitlines() or [""], start=1)]
    known = {n for n, _, _ in rows}
    loose = [m for n, messages in by_line.items() if n not in known for m in messages]
    return rows, loose


def _study_text(request):
    """(text, name) of the uploaded or pasted study file, or (None, problem)."""
    upload = request.FILES.get("study_file")
    if upload is not None:
        if upload.size > MAX_STUDY_FILE:
            return None, f"the study file is larger than {MAX_STUDY_FILE // 1024} KiB"
        data, name = upload.read(), upload.name
    else:
        data, name = request.POST.get("text", "").encode(), "pasted study file"
    if not data.strip():
        return None, "choose a study file (YAML) or paste one"
    try:
        return data.decode("utf-8-sig"), name
    except UnicodeDecodeError as error:
        return None, f"{name}: not UTF-8 text (byte {error.start})"


def _save(upload, target):
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "wb") as out:
        for chunk in upload.chunks():
            out.write(chunk)


def _manifest_paths(path) -> tuple[dict, list[str]]:
    """(file name -> the relative path under which the manifest lists it, problems). On the web a
    manifest names the files uploaded with it: an absolute path or one that climbs out of its folder
    would import whatever the server holds there, and two paths that end in the same name would both get
    one upload (files are matched to the manifest by name)."""
    from stimuli.manifest import ManifestError, manifest_rows

    try:
        rows = manifest_rows(path)
    except (ManifestError, ValueError, OSError):
        return {}, []  # the import itself reports what is wrong with the manifest
    out: dict = {}
    problems = []
    for line, values, _ in rows:
        text = str((values or {}).get("file") or "")
        relative = Path(text)
        if not relative.parts or relative.name in ("", ".", ".."):
            continue   # the import names an empty or missing file
        if relative.is_absolute() or text.startswith("~") or ".." in relative.parts:
            problems.append(f"line {line}, field file: {text}: a manifest uploaded here names the files uploaded "
                            "with it (a path inside its folder, without .. or a leading / or ~)")
        elif relative.name in out and out[relative.name] != relative:
            problems.append(f"line {line}, field file: {text}: another line names a file {relative.name!r} too "
                            f"({out[relative.name]}); uploaded files are matched by name: give them distinct names")
        else:
            out[relative.name] = relative
    return out, problems


def _import_manifest(request, set_name):
    """Import the uploaded manifest (and media files) into ``set_name``; returns a list of problems."""
    from stimuli.importer import ImportError_, import_stimuli
    from stimuli.manifest import ManifestError
    from stimuli.register import RegistrationError

    manifest = request.FILES["manifest"]
    with tempfile.TemporaryDirectory(prefix="vpl-upload-") as folder:
        manifest_path = Path(folder) / get_valid_filename(Path(manifest.name).name)
        _save(manifest, manifest_path)
        # The manifest's relative paths resolve against its folder: each uploaded file goes where the
        # manifest names a file of that name (media/s1.wav), or beside the manifest.
        wanted, problems = _manifest_paths(manifest_path)
        uploaded: set[str] = set()
        for upload in request.FILES.getlist("media"):
            name = Path(upload.name.replace("\\", "/")).name
            if name in ("", ".", ".."):
                problems.append(f"an uploaded media file has no usable name ({upload.name!r})")
                continue
            if name in uploaded:
                problems.append(f"two uploaded files are named {name!r}; give them distinct names")
                continue
            uploaded.add(name)
            relative = wanted.get(name) or Path(get_valid_filename(name))
            if relative.name == manifest_path.name and relative.parent == Path("."):
                problems.append(f"an uploaded media file is named {name!r}, as the manifest is")
                continue
            _save(upload, Path(folder) / relative)
        if problems:
            return problems
        try:
            result = import_stimuli(manifest_path, set_name, transcode=request.POST.get("transcode") == "yes")
        except (ManifestError, ImportError_, RegistrationError) as error:
            return [_hide_folder(str(error), folder)]
    return [_hide_folder(f, folder) for f in result.failed]


def _hide_folder(message: str, folder: str) -> str:
    """A message without the server's temporary folder (a manifest line of "." names it whole)."""
    return message.replace(folder + "/", "").replace(folder, ".")


def _render(request, context, status=200):
    return render(request, "studies/study_upload.html", context, status=status)


@staff_required
def study_upload(request):
    if request.method != "POST":
        return _render(request, {})
    text, name = _study_text(request)
    if text is None:
        return _render(request, {"problems": [name]}, status=400)
    try:
        spec = load_text(text, name)
    except StudyFileError as error:
        rows, loose = _numbered(text, error.problems)
        return _render(request, {"name": name, "rows": rows, "problems": loose}, status=400)
    if request.FILES.get("manifest"):
        failed = _import_manifest(request, spec.stimulus_set)
        if failed:
            rows, _ = _numbered(text, [])
            return _render(request, {"name": name, "rows": rows,
                                     "problems": ["the manifest could not be imported:", *failed]}, status=400)
    try:
        study, action = save(spec, text, name)
    except StudyFileError as error:
        rows, loose = _numbered(text, error.problems)
        return _render(request, {"name": name, "rows": rows, "problems": loose}, status=400)
    return redirect(reverse("study_dashboard", args=[study.slug]) + f"?loaded={action.split(' ')[0]}")


