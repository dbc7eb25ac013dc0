"""Admitting raters: one trial list per person, written whole at start, within the study's quota."""
import functools
import json
from datetime import timedelta

from django.db import IntegrityError, connection, transaction
from django.db.models import Count, Q
from django.http import Http404
from django.utils import timezone

from stimuli.models import Stimulus, StimulusAlias
from vpl.model_rows import ModelColumns

from .kinds import get_kind, rater_seed
from .models import DONE, ENDED, Rater, Response, Study, Trial
from .plain_sql import rater_columns, rater_sql, read_rater
from .studyfile import study_design_hash
from .recruitment import note_platform_ids


class StudyFull(Exception):
    """Every quota slot is held by a rater who is active or finished."""


def study_config(study):
    """The study's options with every default filled in and checked. Kept on the instance for as long as
    kind and options are unchanged: a rater request asks for it more than once (language, view, answer).
    The result is shared (by every request reading the same options): read it, never change it."""
    key = (study.kind, json.dumps(study.config, sort_keys=True, default=str))
    cached = study.__dict__.get("_full_config")
    if cached is None or cached[0] != key:
        cached = study.__dict__["_full_config"] = (key, _full_config(*key))
    return cached[1]


@functools.lru_cache(maxsize=256)
def _full_config(kind: str, options: str) -> dict:
    """Checking every option costs more than the rest of a submit's validation (0.05 ms), and each rater
    request of a study asks for the same options: checked once per process, keyed by their canonical JSON."""
    return get_kind(kind).full_config(json.loads(options))


def _has_item_field():
    return any(f.name == "item" for f in Stimulus._meta.get_fields())


def stimulus_dicts(study):
    """The study's stimuli as plain dicts: the set's, narrowed to the study's conditions and items."""
    config = study_config(study)
    fields = ["id", "condition", "speaker", "sentence", "mismatched", "checksum"] + (["item"] if _has_item_field() else [])
    rows = Stimulus.objects.filter(stimulus_set=study.stimulus_set)
    if config["conditions"]:
        rows = rows.filter(condition__in=[c["name"] for c in config["conditions"]])
    rows = list(rows.values(*fields))
    for row in rows:
        row["item"] = row.get("item") or row["sentence"]
    if config["items"]:
        wanted = set(config["items"])
        rows = [row for row in rows if row["item"] in wanted]
    return rows


def study_conditions(study):
    """The study's conditions as the shared contract has them: ``{name, display, order, role}``.

    From the study file when it lists them; otherwise derived from the stimulus set (first
    appearance in the set's order, display = name).
    """
    listed = study_config(study)["conditions"]
    if listed:
        return [dict(c) for c in listed]
    names = []
    for name in Stimulus.objects.filter(stimulus_set=study.stimulus_set).values_list("condition", flat=True):
        if name not in names:
            names.append(name)
    return [{"name": n, "display": n, "order": i, "role": ""} for i, n in enumerate(names)]


def release_abandoned(study, now=None):
    """Free the slots of raters silent for longer than ``abandon_minutes``; returns how many."""
    minutes = int(study_config(study)["abandon_minutes"])
    if minutes <= 0:
        return 0
    cutoff = (now or timezone.now()) - timedelta(minutes=minutes)
    stale = study.raters.filter(released=False, last_seen__lt=cutoff).exclude(state__in=[DONE, ENDED])
    return stale.update(released=True)


def holding_slots(study):
    return study.raters.filter(released=False)


def _coverage(study):
    """Stimulus id -> trials of raters still holding a slot (attention checks and practice excluded)."""
    trials = Trial.objects.filter(rater__study=study, rater__released=False, session__gt=0, attention_check="")
    coverage = {}
    for field in ("stimulus_id", "left_id", "right_id"):
        for row in trials.filter(**{f"{field}__isnull": False}).values(field).annotate(n=Count("id")):
            coverage[row[field]] = coverage.get(row[field], 0) + row["n"]
    return coverage


def _take_back_slot(study, rater, quota):
    """A released rater who came back takes a slot again, or StudyFull when none is free (``study`` locked)."""
    if rater.released and rater.state not in (DONE, ENDED):
        if quota and holding_slots(study).count() >= quota:
            raise StudyFull(study.slug)
        rater.released = False


def reclaim_slot(rater):
    """For a rater released as abandoned who comes back through its own pages (not the study link): take
    a slot again, as admit does on a resume, or raise StudyFull. The study row is locked first, as admit
    locks it, so this never waits on a rater row while holding the study's."""
    with transaction.atomic():
        study = Study.objects.select_for_update().get(pk=rater.study_id)
        release_abandoned(study)
        rater.refresh_from_db(fields=["released", "state"])
        _take_back_slot(study, rater, int(study_config(study)["quota"]))
        rater.last_seen = timezone.now()
        rater.save(update_fields=["released", "last_seen"])


def admit(study, external_id, platform_study_id="", platform_session_id="", user_agent=""):
    """The rater for ``external_id``: the existing one (resumed) or a new one with its trial list.

    Serialised per study (row lock), so concurrent arrivals get distinct indices and quotas hold.
    """
    for _ in range(3):
        try:
            return _admit_once(study, external_id, platform_study_id, platform_session_id, user_agent)
        except IntegrityError:
            continue  # a concurrent entry for the same person won: the next pass finds that rater
    raise IntegrityError(f"could not admit rater {external_id!r} to study {study.slug}")


def _admit_once(study, external_id, platform_study_id, platform_session_id, user_agent):
    config = study_config(study)
    with transaction.atomic():
        study = Study.objects.select_for_update().get(pk=study.pk)
        rater = study.raters.filter(external_id=external_id).first()
        release_abandoned(study)
        quota = int(config["quota"])
        if rater is not None:
            _take_back_slot(study, rater, quota)
            rater.last_seen = timezone.now()
            filled = note_platform_ids(rater, platform_study_id, platform_session_id)
            rater.save(update_fields=["released", "last_seen", *filled])
            return rater, False
        if quota and holding_slots(study).count() >= quota:
            raise StudyFull(study.slug)
        index = study.raters.count()
        stimuli = stimulus_dicts(study)
        # Only a study that shows each rater a subset steers by coverage.
        coverage = _coverage(study) if config.get("stimuli_per_rater") else None
        specs = get_kind(study.kind).build_trials(stimuli, config, study.seed, index, coverage)
        rater = Rater.objects.create(
            study=study, external_id=external_id, platform_study_id=platform_study_id[:128],
            platform_session_id=platform_session_id[:128], index=index,
            seed=rater_seed(study.seed, index), design_hash=study_design_hash(study), user_agent=user_agent[:300],
        )
        trials = [
            Trial(
                rater=rater, session=s.session, index=i, stimulus_id=s.stimulus, left_id=s.left,
                right_id=s.right, attention_check=s.attention_check, instructed_score=s.instructed_score,
                instructed_side=s.instructed_side, stimuli=list(s.stimuli),
            )
            for i, s in enumerate(specs)
        ]
        Trial.objects.bulk_create(trials)
        kind = get_kind(study.kind)
        for trial, spec in zip(trials, specs):
            if spec.repeat_of is not None:
                trial.repeat_of = trials[spec.repeat_of]
                trial.media_aliases = media_aliases(kind.media(trial))
                trial.save(update_fields=["repeat_of", "media_aliases"])
        return rater, True


def media_aliases(stimulus_ids) -> dict[str, str]:
    """A fresh alias for each stimulus a repeated trial shows again ({stimulus id: alias id})."""
    aliases = [StimulusAlias(stimulus_id=sid) for sid in dict.fromkeys(stimulus_ids)]
    StimulusAlias.objects.bulk_create(aliases)
    return {alias.stimulus_id: alias.id for alias in aliases}


def media_url_ids(trial, stimulus_ids) -> list[str]:
    """The ids a trial page links for ``stimulus_ids``: its aliases where it has them (a repeat)."""
    aliases = trial.media_aliases or {}
    return [aliases.get(sid, sid) for sid in stimulus_ids]


def next_trial(rater):
    """The first unanswered trial up to the rater's current session, or None."""
    return (
        rater.trials.filter(session__lte=rater.session, response__isnull=True).order_by("index").first()
    )


def attention_failures(rater):
    return rater.trials.filter(response__attention_passed=False).count()


def progress(rater):
    """(answered, total) over the analysed trials and attention checks, practice excluded."""
    counts = rater.trials.filter(session__gt=0).aggregate(
        total=Count("id"), answered=Count("id", filter=Q(response__isnull=False))
    )
    return counts["answered"], counts["total"]


MEDIA_COLUMNS = ("stimulus", "left", "right")   # the Trial foreign keys to the stimuli it shows


ID, SESSION, KEY, PASSED, FAILED = range(5)   # a row (a tuple): the trial's id and session, its response's columns


@functools.lru_cache(maxsize=None)
def _trial_list_sql():
    """SELECT the id and session of one rater's trials, in order, with their responses' key, attention
    verdict and playback failure (NULL while unanswered). Plain SQL: this read runs on every trial page and
    submit, and building it through the ORM cost more than running it. The list carries no more columns:
    each one costs on every row (on SQLite 75 rows of every Trial column took 0.21 ms, these five 0.07)."""
    quote = connection.ops.quote_name
    trial = _trial_columns()
    r_col = {name: quote(Response._meta.get_field(name).column)
             for name in ("trial", "key", "attention_passed", "playback_failed")}
    return (
        f"SELECT {trial.column('id')}, {trial.column('session')}, "
        f"r.{r_col['key']}, r.{r_col['attention_passed']}, r.{r_col['playback_failed']} "
        f"FROM {trial.table} "
        f"LEFT OUTER JOIN {quote(Response._meta.db_table)} r ON r.{r_col['trial']} = {trial.column('id')} "
        f"WHERE {trial.column('rater')} = %s ORDER BY {trial.column('index')}")


@functools.lru_cache(maxsize=None)
def _trial_list_column():
    """The same list as _trial_list_sql, as one JSON column of a read of the rater (alias r): a scalar
    subquery, so a trial page reads its rater and the list in one statement. Each element also carries the
    trial's index, by which decode_trial_list orders the list (SQLite's json_group_array has no ORDER BY)."""
    quote = connection.ops.quote_name
    t = {name: "tl." + quote(Trial._meta.get_field(name).column) for name in ("id", "session", "index", "rater")}
    a = {name: "rl." + quote(Response._meta.get_field(name).column)
         for name in ("trial", "key", "attention_passed", "playback_failed")}
    aggregate, array = ("json_agg", "json_build_array") if connection.vendor == "postgresql" else \
        ("json_group_array", "json_array")
    rater_id = rater_columns()[0].column("id")
    return (f"(SELECT {aggregate}({array}({t['id']}, {t['session']}, {a['key']}, {a['attention_passed']}, "
            f"{a['playback_failed']}, {t['index']})) FROM {quote(Trial._meta.db_table)} tl "
            f"LEFT OUTER JOIN {quote(Response._meta.db_table)} rl ON {a['trial']} = {t['id']} "
            f"WHERE {t['rater']} = {rater_id})")


def decode_trial_list(value: str | list | None) -> list[tuple]:
    """The rows of _trial_list_sql from _trial_list_column's value: JSON text on SQLite, already decoded
    by psycopg on PostgreSQL, NULL there when the rater has no trials. The response's key comes as text
    (only whether it is NULL is read from the list)."""
    rows = json.loads(value) if isinstance(value, str) else (value or [])
    rows.sort(key=lambda row: row[5])
    return [tuple(row[:5]) for row in rows]


def rater_with_trial_list(token: str) -> tuple[Rater, list[tuple]]:
    """A trial page's first read, in one statement: the rater whose token this is with its study (as
    rater_with_study) and its trial list (for RaterTrials' ``listed``); Http404 when there is none. Not for
    a submit, whose list must be read after its lock: on PostgreSQL the subquery would see the statement's
    snapshot, from before a concurrent answer that committed while the lock was awaited."""
    found = read_rater(rater_sql(False, _trial_list_column()), [token])
    if found is None:
        raise Http404("no such rater")
    rater, (listed,) = found
    return rater, decode_trial_list(listed)


@functools.lru_cache(maxsize=None)
def _trial_columns():
    return ModelColumns(Trial, "t")


@functools.lru_cache(maxsize=None)
def _trial_row_parts():
    """(select list, join) of a trial's full row: every Trial column, then each shown stimulus's duration
    (what a submit's too-fast check reads) and the media kind of the trial's first stimulus (one item's
    stimuli share it: it tells which player the page needs)."""
    quote = connection.ops.quote_name
    trial = _trial_columns()
    s_col = {name: quote(Stimulus._meta.get_field(name).column) for name in ("id", "media_kind", "duration")}
    stimuli = quote(Stimulus._meta.db_table)
    durations = "".join(
        f"(SELECT m.{s_col['duration']} FROM {stimuli} m WHERE m.{s_col['id']} = {trial.column(name)}), "
        for name in MEDIA_COLUMNS)
    return (f"{trial.sql}, {durations}ms.{s_col['media_kind']}",
            f"LEFT OUTER JOIN {stimuli} ms ON ms.{s_col['id']} = "
            f"COALESCE({trial.column('stimulus')}, {trial.column('left')}) ")


@functools.lru_cache(maxsize=None)
def _trial_rows_sql(count):
    """SELECT the full rows (_trial_row_parts) of ``count`` trials by id."""
    trial = _trial_columns()
    columns, join = _trial_row_parts()
    return (f"SELECT {columns} FROM {trial.table} {join}"
            f"WHERE {trial.column('id')} IN ({', '.join(['%s'] * count)})")


def rater_with_trial(token: str, trial_id: str) -> tuple[Rater | None, tuple | None, list[tuple] | None]:
    """A submit's first read, in one statement: the rater whose token this is, with its study and its row
    locked (as rater_with_study(token, lock=True)), the full row of the trial it answers (for RaterTrials'
    ``read``; None when the rater has no trial of that id), and its trial list (for ``listed``), or None
    when that list may be stale. (None, None, None): no such rater.

    The list is the statement's snapshot. On SQLite that is after the lock (BEGIN IMMEDIATE takes the
    write lock first). On PostgreSQL the snapshot is taken before the row lock is awaited: an answer that
    committed in that time is missing from the list, while the locked row is the newest version. Every
    change to a rater's list after admission (an answer) updates the rater's row in the same transaction,
    so the list is current when the locked row is the version the snapshot saw (the same xmin); otherwise
    None, and RaterTrials reads the list again, after the lock."""
    found = read_rater(_submit_read_sql(), [trial_id, token])
    if found is None:
        return None, None, None
    rater, extra = found
    postgres = connection.vendor == "postgresql"
    current, listed = (extra[-1], extra[-2]) if postgres else (connection.vendor == "sqlite", extra[-1])
    trial_row = tuple(extra[:len(_trial_columns()) + len(MEDIA_COLUMNS) + 1])
    return rater, (trial_row if trial_row[0] is not None else None), \
        (decode_trial_list(listed) if current else None)


@functools.lru_cache(maxsize=None)
def _submit_read_sql():
    """rater_with_trial's statement: the locked rater and study, the answered trial's full row, the trial
    list and, on PostgreSQL, whether the locked row is the version the statement's snapshot saw."""
    quote, rater, trial = connection.ops.quote_name, rater_columns()[0], _trial_columns()
    columns, join = _trial_row_parts()
    columns += f", {_trial_list_column()}"
    if connection.vendor == "postgresql":
        columns += (f", {rater.alias}.xmin = (SELECT seen.xmin FROM {quote(Rater._meta.db_table)} seen "
                    f"WHERE seen.{quote(Rater._meta.pk.column)} = {rater.column('id')})")
    return rater_sql(True, columns, f"LEFT OUTER JOIN {trial.table} ON {trial.column('id')} = %s "
                                    f"AND {trial.column('rater')} = {rater.column('id')} {join}")


@functools.lru_cache(maxsize=None)
def _served_sql():
    quote = connection.ops.quote_name
    served, pk = (quote(Trial._meta.get_field(name).column) for name in ("served_at", "id"))
    return f"UPDATE {quote(Trial._meta.db_table)} SET {served} = %s WHERE {pk} = %s AND {served} IS NULL"


class RaterTrials:
    """A rater's trial list with which trials are answered, read in one query: what a trial page or a
    submit needs (the next trial, the one after it, progress, failed checks) without a query each. The
    trials' own columns are read in a second query, for the rows asked for only: the trial a page shows
    and the one after it (which the page prefetches), or the trial a submit answers."""

    def __init__(self, rater, read=(), listed=None):
        """``read``: full rows (_trial_row_parts) read with the rater already (rater_with_trial);
        ``listed``: the list, read with the rater already (rater_with_trial_list)."""
        self.rater = rater
        if listed is not None:
            self._rows = listed
        else:
            with connection.cursor() as cursor:
                cursor.execute(_trial_list_sql(), [rater.pk])
                self._rows = list(cursor.fetchall())   # of tuples: a list per row cost 7 us for 75 rows
        self._by_id = {row[ID]: i for i, row in enumerate(self._rows)}
        self._read = {}   # position -> (Trial's values, the shown stimuli's durations, media kind)
        for row in read:
            if row[0] in self._by_id:
                self._keep(self._by_id[row[0]], row)

    def _keep(self, i, row):
        n = len(_trial_columns())
        self._read[i] = (row[:n], row[n:n + len(MEDIA_COLUMNS)], row[-1])

    def _same_session(self, i, j):
        return j < len(self._rows) and self._rows[j][SESSION] == self._rows[i][SESSION]

    def _row(self, i, *also):
        """The columns of the trial at position i, read with those at positions ``also`` if not read yet."""
        if i not in self._read:
            wanted = [k for k in (i, *also) if k not in self._read]
            with connection.cursor() as cursor:
                cursor.execute(_trial_rows_sql(len(wanted)), [self._rows[k][ID] for k in wanted])
                found = {row[0]: row for row in cursor.fetchall()}
            for k in wanted:
                self._keep(k, found[self._rows[k][ID]])
        return self._read[i]

    def get(self, i):
        """Trial object for position i, its values converted as the ORM would (e.g. SQLite's datetimes).
        The trial after it in the same session is read in the same query: a page shows one and prefetches
        the next."""
        following = (i + 1,) if self._same_session(i, i + 1) else ()
        return _trial_columns().build(self._row(i, *following)[0])

    def mark_served(self, trial, now):
        """Record when the trial's page was first sent (kept if another request recorded it first)."""
        trial.served_at = now
        with connection.cursor() as cursor:
            cursor.execute(_served_sql(), [connection.ops.adapt_datetimefield_value(now), trial.pk])

    def with_stimuli(self, i):
        """As get (without the next trial), with the trial's stimuli attached as their id and duration only
        (what the too-fast check reads; any other field is fetched on first use)."""
        values, durations, _ = self._row(i)
        trial = _trial_columns().build(values)
        for name, duration in zip(MEDIA_COLUMNS, durations):
            stimulus_id = getattr(trial, f"{name}_id")
            if stimulus_id is not None:
                setattr(trial, name, Stimulus.from_db(connection.alias, ["id", "duration"], [stimulus_id, duration]))
        return trial

    def position(self, trial_id):
        """Index of the trial in the list, or None when it is not this rater's."""
        return self._by_id.get(trial_id)

    def answered(self, i):
        return self._rows[i][KEY] is not None

    def media_kind(self, i):
        """"audio" or "video": which player the trial at position i needs."""
        return self._row(i)[2] or "video"

    def mark_answered(self, i, response):
        row = self._rows[i]
        self._rows[i] = (row[ID], row[SESSION], response.key, response.attention_passed, response.playback_failed)

    def next_position(self):
        """As next_trial: the first unanswered trial up to the rater's current session."""
        for i, row in enumerate(self._rows):
            if row[SESSION] <= self.rater.session and row[KEY] is None:
                return i
        return None

    def next_trial(self):
        i = self.next_position()
        return None if i is None else self.get(i)

    def following(self, i):
        """The trial after position i in the same session (answered or not), or None."""
        if self._same_session(i, i + 1):
            return self.get(i + 1)
        return None

    def progress(self):
        """As progress(): (answered, total) over the trials outside practice."""
        scored = [row for row in self._rows if row[SESSION] > 0]
        return sum(row[KEY] is not None for row in scored), len(scored)

    # SQLite returns booleans as 0/1, PostgreSQL as False/True; an unanswered trial has None
    def attention_failures(self):
        return sum(row[PASSED] is not None and not row[PASSED] for row in self._rows)

    def playback_failures(self):
        return sum(bool(row[FAILED]) for row in self._rows)

    def has_session_after(self, session):
        return any(row[SESSION] > session for row in self._rows)
