"""Import a researcher's own media files into a stimulus set, from a manifest (stimuli.manifest).

Every file goes through stimuli.register (probe, decode check, metadata strip, opaque id, atomic
publish, row), then each item that gained a stimulus is padded to one size. Safe to interrupt and to
run again: ids are reserved in the set's row before any file is written, a file already imported
from the same bytes is kept, and a killed run's temporary files are removed by the next one.
"""
import json
import logging
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from django.conf import settings
from django.db.models import Count

from synthesis.io import atomic_write

from . import media
from .manifest import read_manifest
from .models import Stimulus, StimulusSet
from .names import set_name_problem
from .register import (container_of, file_sha256, masters_root, pad_items, register_stimulus, remove_partials,
                       reserve_ids, set_lock)
from .usage import set_users

logger = logging.getLogger("stimuli")
IMPORTED = "import"


class ImportError_(RuntimeError):
    """The import cannot start (a bad set name, or the set belongs to a build); the message says why."""


@dataclass
class ImportResult:
    stimulus_set: StimulusSet | None   # None: nothing was imported into a set this run would have made
    imported: list = field(default_factory=list)
    kept: list = field(default_factory=list)
    updated: list = field(default_factory=list)
    failed: list = field(default_factory=list)  # "line N (file): reason"
    sizes: dict = field(default_factory=dict)  # {item: padded size}
    manifest: Path | None = None


def open_import_set(name):
    """(the import set named ``name``, whether this call created it)."""
    stim_set, created = StimulusSet.objects.get_or_create(
        name=name, defaults={"design": IMPORTED, "corpus_id": "", "corpus_synthetic": False, "seed": 0,
                             "config": {"source": IMPORTED, "ids": {}}})
    if stim_set.design != IMPORTED:
        raise ImportError_(f"stimulus set {name!r} was built by regenerate_stimuli (design {stim_set.design!r}); "
                           "import into another --set name")
    return stim_set, created


def is_intact(row):
    served = Path(settings.STIMULI_ROOT) / row.file_name
    return (masters_root() / row.file_name).is_file() and served.is_file() and file_sha256(served) == row.checksum


def import_stimuli(manifest_path, set_name: str, *, transcode: bool = False, keep_audio_format: bool = False,
                   progress=None) -> ImportResult:
    """Import every file of the manifest into ``set_name``; raises ManifestError before touching anything
    when the manifest itself is at fault. Files that cannot be used are listed in ``result.failed``.
    Compressed audio is stored as PCM WAV (media.SIZE_REVEALING_AUDIO) unless ``keep_audio_format``."""
    problem = set_name_problem(set_name)
    if problem:
        raise ImportError_(f"--set: {problem}")
    entries = read_manifest(manifest_path)
    with set_lock(set_name):
        stim_set, created = open_import_set(set_name)
        result = ImportResult(stim_set)
        ids = reserve_ids(stim_set, [e.key for e in entries])
        remove_partials(ids.values())
        rows = {r.key: r for r in Stimulus.objects.filter(stimulus_set=stim_set)}
        users = set_users(stim_set)
        todo = []
        for entry in entries:
            row = rows.get(entry.key)
            checksum = file_sha256(entry.path)
            if row is None and users:
                # A new stimulus would change what later raters are shown (and re-pad its item's files)
                # under a design whose hash says nothing changed.
                result.failed.append(f"{entry.where()}: item {entry.item!r} condition {entry.condition!r} is new, "
                                     f"but {', '.join(users)} already has raters on set {set_name!r}; a set's "
                                     "stimuli never change under a study (import into a new --set)")
            elif row is not None and row.source_checksum != checksum:
                result.failed.append(f"{entry.where()}: item {entry.item!r} condition {entry.condition!r} was "
                                     "imported from a different file; a set's media never change under a study "
                                     "(import into a new --set)")
            elif row is not None and is_intact(row):
                if row.attributes != entry.attributes:
                    Stimulus.objects.filter(pk=row.pk).update(attributes=entry.attributes)
                    result.updated.append(entry)
                result.kept.append(entry)
            else:
                todo.append((entry, checksum))
        plans = plan_formats(todo, rows.values(), transcode, result, keep_audio_format)
        for i, (entry, checksum) in enumerate(todo):
            if entry.key not in plans:
                continue
            if progress:
                progress(f"[{i + 1}/{len(todo)}] {entry.path}")
            try:
                register_stimulus(stim_set, entry.key, ids[entry.key], entry.path, condition=entry.condition,
                                  item=entry.item, attributes=entry.attributes, transcode=transcode,
                                  transcode_to=plans[entry.key], source_checksum=checksum)
                result.imported.append(entry)
            except media.MediaError as error:
                result.failed.append(f"{entry.where()}: {entry.path}: {error}")
        # Items that gained a stimulus, and any a killed run left registered but not yet padded.
        uneven = (Stimulus.objects.filter(stimulus_set=stim_set).values("item")
                  .annotate(sizes=Count("size", distinct=True)).filter(sizes__gt=1).values_list("item", flat=True))
        result.sizes = pad_items(stim_set, {e.item for e in result.imported} | set(uneven))
        if created and not Stimulus.objects.filter(stimulus_set=stim_set).exists():
            # Nothing could be imported into a set this run made: leave no empty set behind for a study
            # form to offer (its reserved ids name no file; a rerun reserves them afresh).
            stim_set.delete()
            result.stimulus_set = None
        else:
            result.manifest = write_set_manifest(stim_set)
    logger.info("import into %s: %d imported, %d kept, %d failed", set_name, len(result.imported),
                len(result.kept), len(result.failed))
    return result


def plan_formats(todo, existing, transcode, result, keep_audio_format=False):
    """{key: container to transcode to, or None} for the entries that can go ahead. Every stimulus of an
    item must end up in one container and media kind (a rater must not tell conditions apart by type):
    the container of the item's stored files, else of its playable files when they agree, else the
    default. Files not in it are transcoded when allowed, else refused. Audio goes to PCM WAV unless
    ``keep_audio_format`` or the item is stored in another container already: a compressed file's encoded
    size can be read from its first bytes (media.SIZE_REVEALING_AUDIO), and decoding a playable file to
    PCM loses nothing, so that needs no --transcode."""
    probed = {}
    for entry, _ in todo:
        try:
            probed[entry.key] = media.inspect(entry.path)
        except media.MediaError as error:
            result.failed.append(f"{entry.where()}: {entry.path}: {error}")
    by_item = defaultdict(list)
    for entry, _ in todo:
        if entry.key in probed:
            by_item[entry.item].append(entry)
    have = defaultdict(set)
    for row in existing:
        have[row.item].add((row.media_kind, container_of(row.file_name)))
    plans = {}
    for item, entries in by_item.items():
        kinds = {probed[e.key].kind for e in entries} | {kind for kind, _ in have[item]}
        if len(kinds) > 1:
            result.failed.extend(f"{e.where()}: item {item!r} mixes audio and video stimuli" for e in entries)
            continue
        kind = kinds.pop()
        stored = {container for _, container in have[item]}
        playable = {probed[e.key].container for e in entries if probed[e.key].playable}
        if stored:
            common = stored.pop()
        elif kind == "audio" and not keep_audio_format:
            common = "wav"
        elif len(playable) == 1:
            common = playable.pop()
        else:
            common = media.DEFAULT_CONTAINER[kind]
        for e in entries:
            info = probed[e.key]
            if info.playable and info.container == common:
                plans[e.key] = None
            elif transcode or (info.playable and kind == "audio" and common == "wav" and not keep_audio_format):
                plans[e.key] = common
            elif not info.playable:
                result.failed.append(f"{e.where()}: {e.path}: {info.problem}; --transcode re-encodes it")
            else:
                result.failed.append(f"{e.where()}: item {item!r} mixes file formats ({info.container} here, "
                                     f"{common} for its other files); a rater must not tell conditions apart by "
                                     "type: use one format per item, or --transcode to re-encode to one")
    return plans


def write_set_manifest(stim_set):
    """For researchers only (never served): every id with its condition, item, attributes and checksums."""
    stimuli = [
        {"id": s.id, "file": s.file_name, "condition": s.condition, "item": s.item, "media_kind": s.media_kind,
         "attributes": s.attributes, "duration": s.duration, "bytes": s.size, "sha256": s.checksum,
         "source_sha256": s.source_checksum}
        for s in Stimulus.objects.filter(stimulus_set=stim_set).order_by("item", "condition")
    ]
    path = Path(settings.MEDIA_ROOT) / "manifests" / f"{stim_set.name}.json"
    with atomic_write(path, "w") as f:
        f.write(json.dumps({"set": stim_set.name, "source": IMPORTED, "stimuli": stimuli}, indent=1))
    return path
