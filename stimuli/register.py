"""The one way a media file becomes a stimulus, for rendered videos (regenerate_stimuli) and imported
files (import_stimuli) alike.

``register_stimulus`` probes the file (it must decode and have a duration and streams a browser plays,
or be transcoded), strips its metadata into a private master copy, publishes a served copy under the
opaque id and creates or updates the row; each file is written under a hidden temporary name and
renamed into place, so a killed run leaves nothing half-made. ``pad_item`` then pads every stimulus of
one item to the same byte size from the masters (again when a new stimulus of the item arrives).

Masters live in MEDIA_ROOT/masters (never served); served files in STIMULI_ROOT.
"""
import fcntl
import hashlib
import logging
import os
import shutil
from contextlib import contextmanager
from pathlib import Path

from django.conf import settings
from django.db import transaction
from django.utils import timezone

from vpl.ids import opaque_id
from synthesis.conditions import CONDITIONS
from synthesis.corpus.base import EMOTION_CODES
from synthesis.io import partial_path, publish, remove, remove_partials as remove_partials_of

from . import media
from .models import Stimulus
from .mp4_samples import NoVideoTrack, SampleLayoutError, equalize
from .padding import PaddingError, item_target, pad

logger = logging.getLogger("stimuli")
PAD_ATTEMPTS = 8
# Served files all carry this modification time, so a front server's Last-Modified and mtime-based
# ETag (nginx: mtime and size) say nothing about when, or in which order, stimuli were made.
SERVED_MTIME = 946684800  # 2000-01-01T00:00:00Z


class RegistrationError(RuntimeError):
    """The stimulus set cannot be changed as asked (e.g. another run holds it); the message says why."""


def masters_root() -> Path:
    return Path(settings.MEDIA_ROOT) / "masters"


def file_sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def new_stimulus_id(taken) -> str:
    """An opaque id that is unused and, as a file name, spells no condition or emotion by chance."""
    banned = list(CONDITIONS) + list(EMOTION_CODES)
    while True:
        candidate = opaque_id()
        if candidate not in taken and not any(word in candidate.lower() for word in banned):
            return candidate


def reserve_ids(stim_set, keys) -> dict:
    """{key: id} for every key, stored in the set's row before any file is written, so an interrupted
    run reuses the ids (and overwrites whatever it left under them)."""
    ids = dict(stim_set.config.get("ids", {}))
    ids.update(Stimulus.objects.filter(stimulus_set=stim_set).values_list("key", "id"))
    for key in keys:
        if key not in ids:
            ids[key] = new_stimulus_id(set(ids.values()))
    if ids != stim_set.config.get("ids"):
        stim_set.config["ids"] = ids
        stim_set.save(update_fields=["config"])
    return ids


@contextmanager
def set_lock(set_name):
    """One build or import per set at a time; the OS drops the lock if the process dies."""
    path = Path(settings.MEDIA_ROOT) / "manifests" / f".{set_name}.lock"
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RegistrationError(f"another build or import of stimulus set {set_name!r} holds {path}") from None
        yield


def remove_partials(ids, folders=None):
    """Temporary files left under these ids by a killed run (other sets' runs may be going on)."""
    for directory in folders or (Path(settings.STIMULI_ROOT), masters_root()):
        if Path(directory).is_dir():
            for sid in ids:
                remove_partials_of(directory, sid)


def container_of(file_name) -> str:
    return media.EXTENSIONS["." + str(file_name).rpartition(".")[2].lower()]


def check_playable(path, info: media.MediaInfo) -> None:
    media.check_decodes(path)
    leaks = media.blind_leaks(info)
    if leaks:
        raise media.MediaError(f"its metadata still names {leaks} after stripping")


def register_stimulus(stim_set, key: str, stimulus_id: str, source, *, condition: str, item: str,
                      attributes: dict | None = None, fields: dict | None = None, transcode: bool = False,
                      transcode_to: str | None = None, claimed_suffix: str | None = None, source_checksum: str | None = None) -> Stimulus:
    """Make ``source`` the stimulus ``stimulus_id`` (natural key ``key``) of ``stim_set``.

    Raises media.MediaError (the message says why; nothing is left behind) when the file cannot be
    used. ``transcode`` re-encodes a file browsers would not play, ``transcode_to`` any file (so all of
    an item's files share one format) to the container ``transcode_to``. ``fields`` are further model fields (the paper's speaker, emotion...). The
    served copy is padded on its own; call ``pad_item`` once the item's stimuli are all registered.
    """
    source = Path(source)
    source_checksum = source_checksum or file_sha256(source)
    info = media.inspect(source, claimed_suffix)
    media.check_decodes(source)
    masters, served_dir = masters_root(), Path(settings.STIMULI_ROOT)
    masters.mkdir(parents=True, exist_ok=True)
    served_dir.mkdir(parents=True, exist_ok=True)
    work = partial_path(masters / stimulus_id)  # scratch folder, by synthesis.io's rule for leftovers
    work.mkdir()
    try:
        if transcode_to or not info.playable:
            if not (transcode or transcode_to):
                raise media.MediaError(f"{info.problem}; --transcode re-encodes it")
            container = transcode_to or media.DEFAULT_CONTAINER[info.kind]
            converted = work / f"transcoded{media.STORED_EXTENSION[(container, info.kind)]}"
            media.transcode(source, converted, info.kind, container)
            info = media.inspect(converted)
            if not info.playable:
                raise media.MediaError(f"still not playable after transcoding: {info.problem}")
            source = converted
        file_name = f"{stimulus_id}{info.extension}"
        master = masters / file_name
        partial = partial_path(master)
        try:
            media.strip(source, partial, info)
            stripped = media.inspect(partial, info.extension)
            check_playable(partial, stripped)
            publish(partial, master, durable=True)
        finally:
            partial.unlink(missing_ok=True)
    finally:
        remove(work)
    data = master.read_bytes()
    padded = _pad_all({file_name: data})[file_name]
    _publish_served(file_name, padded)
    values = {
        "condition": condition, "item": item, "attributes": attributes or {}, "media_kind": stripped.kind,
        "duration": stripped.duration, "checksum": hashlib.sha256(padded).hexdigest(),
        "source_checksum": source_checksum, "size": len(padded), "file_name": file_name,
        "rendered": timezone.now(), **(fields or {}),
    }
    with transaction.atomic():
        row, _ = Stimulus.objects.update_or_create(stimulus_set=stim_set, key=key, defaults=values,
                                                   create_defaults={**values, "id": stimulus_id})
    # A file under the same id in another format (the source was replaced) must not linger.
    for folder in (masters, served_dir):
        for other in folder.glob(f"{stimulus_id}.*"):
            if other.name != file_name:
                other.unlink(missing_ok=True)
    return row


def _pad_all(files: dict, media_kind: str = "") -> dict:
    """{file name: padded bytes}, all of one size: the smallest target every container can meet.
    ``media_kind`` ("audio" or "video", the stimuli's) tells audio in MP4 or WebM from video."""
    containers = {container_of(name) for name in files}
    if len(containers) != 1:
        raise media.MediaError(f"one item mixes containers {sorted(containers)}; its files would differ in type")
    container = containers.pop()
    audio_only = container in media.SIZE_REVEALING_AUDIO and (
        media_kind == "audio" or container not in ("mp4", "webm"))
    if container == "mp4" and len(files) > 1:
        try:
            files = equalize(files)   # one sample table: the frames' encoded sizes no longer differ
        except NoVideoTrack:
            audio_only = True
        except SampleLayoutError as error:
            logger.warning("mp4 files %s padded to one size only, their frame sizes still differ: %s",
                           ", ".join(sorted(files)), error)
    if audio_only and len(files) > 1:
        logger.warning("%s audio files %s padded to one size only: each one's encoded size can still be read "
                       "from its first bytes (import them as PCM WAV: import_stimuli without "
                       "--keep-audio-format)", container, ", ".join(sorted(files)))
    sizes = [len(data) for data in files.values()]
    last = None
    for attempt in range(PAD_ATTEMPTS):
        target = item_target(sizes, attempt)
        try:
            return {name: pad(data, container, target) for name, data in files.items()}
        except PaddingError as error:
            last = error
    raise media.MediaError(f"cannot pad to a common size: {last}")


def _publish_served(file_name, data):
    final = Path(settings.STIMULI_ROOT) / file_name
    partial = partial_path(final)
    try:
        partial.write_bytes(data)
        info = media.inspect(partial, final.suffix)
        check_playable(partial, info)  # the padding must leave it playable
        os.utime(partial, (SERVED_MTIME, SERVED_MTIME))
        publish(partial, final, durable=True)
    finally:
        partial.unlink(missing_ok=True)


def pad_item(stim_set, item: str) -> int | None:
    """Pad every stimulus of ``item`` to one size from its master; rewrite only files that change.
    Returns the common size (None for an item without stimuli)."""
    rows = list(Stimulus.objects.filter(stimulus_set=stim_set, item=item))
    if not rows:
        return None
    masters = masters_root()
    files = {}
    for row in rows:
        master = masters / row.file_name
        if not master.is_file():  # a row from before masters existed: its served file is unpadded
            shutil.copyfile(Path(settings.STIMULI_ROOT) / row.file_name, partial := partial_path(master))
            publish(partial, master, durable=True)
        files[row.file_name] = master.read_bytes()
    kinds = {row.media_kind for row in rows}
    if len(kinds) != 1:
        raise media.MediaError(f"item {item!r} mixes {sorted(kinds)} stimuli")
    padded = _pad_all(files, kinds.pop())
    for row in rows:
        data = padded[row.file_name]
        checksum = hashlib.sha256(data).hexdigest()
        served = Path(settings.STIMULI_ROOT) / row.file_name
        if checksum == row.checksum and served.is_file() and served.stat().st_size == len(data):
            continue
        _publish_served(row.file_name, data)
        Stimulus.objects.filter(pk=row.pk).update(checksum=checksum, size=len(data))
    return len(next(iter(padded.values())))


def pad_items(stim_set, items=None) -> dict:
    """pad_item for each of ``items`` (default: every item of the set); {item: size}."""
    if items is None:
        items = Stimulus.objects.filter(stimulus_set=stim_set).values_list("item", flat=True).distinct()
    return {item: pad_item(stim_set, item) for item in sorted(set(items))}
