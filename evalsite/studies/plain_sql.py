"""The rater hot path's statements in plain SQL: reads whose rows become model instances as the ORM would
build them, and the submit's INSERT and UPDATE.

Every trial page and every submit reads the rater with its study, and every submit inserts an answer and
updates the rater; compiling those statements through the ORM cost more CPU than running them (a
``select_related`` read, ``create`` and ``save(update_fields=...)`` each 0.1-0.25 ms of compiling), so the
SQL is built once per process. Values pass through the same field methods the ORM uses (``pre_save`` for
``auto_now_add``, ``get_db_prep_save``; the ORM's converters on the way back), so what is stored and what
comes back is what the ORM would store and return.
"""
import functools

from django.db import connection
from django.db.models import Model
from django.http import Http404

from .models import Rater, Study


class ModelColumns:
    """One model's concrete columns under a table alias, and instances built from their values."""

    def __init__(self, model: type[Model], alias: str):
        self.model = model
        self.alias = alias
        self.fields = list(model._meta.concrete_fields)
        self.attnames = [f.attname for f in self.fields]
        quote = connection.ops.quote_name
        self.sql = ", ".join(f"{alias}.{quote(f.column)}" for f in self.fields)
        self.converters = []
        for j, field in enumerate(self.fields):
            found = connection.ops.get_db_converters(field.get_col(model._meta.db_table)) + \
                field.get_db_converters(connection)
            if found:
                self.converters.append((j, field, tuple(found)))

    def __len__(self) -> int:
        return len(self.fields)

    def build(self, values) -> Model:
        """An instance from this model's values, in column order (a slice of a row)."""
        values = list(values)
        for j, field, converters in self.converters:
            for convert in converters:
                values[j] = convert(values[j], field, connection)
        return self.model.from_db(connection.alias, self.attnames, values)

    def column(self, name: str) -> str:
        return f"{self.alias}.{connection.ops.quote_name(self.model._meta.get_field(name).column)}"

    @property
    def table(self) -> str:
        return f"{connection.ops.quote_name(self.model._meta.db_table)} {self.alias}"


def _returns_pk(model: type[Model]) -> bool:
    return bool(getattr(model._meta.pk, "db_returning", False))   # an automatic primary key


@functools.lru_cache(maxsize=None)
def _insert_sql(model: type[Model]) -> tuple[list, str]:
    quote, pk = connection.ops.quote_name, model._meta.pk
    fields = [f for f in model._meta.concrete_fields if not (_returns_pk(model) and f is pk)]
    sql = (f"INSERT INTO {quote(model._meta.db_table)} ({', '.join(quote(f.column) for f in fields)}) "
           f"VALUES ({', '.join(['%s'] * len(fields))})")
    return fields, sql + f" RETURNING {quote(pk.column)}" if _returns_pk(model) else sql


def insert(instance: Model) -> Model:
    """INSERT a new instance, as ``save()`` would: every concrete field but an automatic primary key, which
    is then set from the database's RETURNING."""
    fields, sql = _insert_sql(type(instance))
    values = [f.get_db_prep_save(f.pre_save(instance, True), connection) for f in fields]
    with connection.cursor() as cursor:
        cursor.execute(sql, values)
        if _returns_pk(type(instance)):
            instance.pk = cursor.fetchone()[0]
    instance._state.adding, instance._state.db = False, connection.alias
    return instance


@functools.lru_cache(maxsize=None)
def _update_sql(model: type[Model], names: tuple[str, ...]) -> tuple[list, str]:
    quote, meta = connection.ops.quote_name, model._meta
    fields = [meta.get_field(name) for name in names]
    columns = ", ".join(f"{quote(f.column)} = %s" for f in fields)
    return fields, f"UPDATE {quote(meta.db_table)} SET {columns} WHERE {quote(meta.pk.column)} = %s"


def update(instance: Model, names: tuple[str, ...]) -> None:
    """UPDATE the named fields of an instance's row, as ``save(update_fields=names)`` would, less its check
    that the row still exists (the callers hold the row's lock)."""
    fields, sql = _update_sql(type(instance), names)
    values = [f.get_db_prep_save(f.pre_save(instance, False), connection) for f in fields]
    with connection.cursor() as cursor:
        cursor.execute(sql, values + [instance.pk])


@functools.lru_cache(maxsize=None)
def _rater_columns() -> tuple[ModelColumns, ModelColumns, str]:
    rater, study = ModelColumns(Rater, "r"), ModelColumns(Study, "s")
    sql = (f"SELECT {rater.sql}, {study.sql} FROM {rater.table} "
           f"INNER JOIN {study.table} ON {study.column('id')} = {rater.column('study')} "
           f"WHERE {rater.column('token')} = %s")
    return rater, study, sql


def rater_with_study(token: str, lock: bool = False) -> Rater | None:
    """The rater whose token this is, its study attached (one query), or None.

    ``lock``: inside a transaction, lock the rater's row only (FOR UPDATE OF the rater, where the database
    has row locks): the study row it joins is shared by every rater of the study.
    """
    rater_cols, study_cols, sql = _rater_columns()
    if lock and connection.features.has_select_for_update_of:
        sql += " FOR UPDATE OF r"
    with connection.cursor() as cursor:
        cursor.execute(sql, [token])
        row = cursor.fetchone()
    if row is None:
        return None
    rater = rater_cols.build(row[:len(rater_cols)])
    rater.study = study_cols.build(row[len(rater_cols):])
    return rater


def rater_or_404(token: str) -> Rater:
    rater = rater_with_study(token)
    if rater is None:
        raise Http404("no such rater")
    return rater
