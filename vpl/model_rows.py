"""Model instances from and to table rows without the ORM's query compiler, for a few hot statements.

Compiling a statement through the ORM can cost more CPU than running it (a ``select_related`` read,
``create`` and ``save(update_fields=...)`` each 0.1-0.25 ms, bench/README.md), so callers build their SQL
once per process from these columns. Values pass through the same field methods the ORM uses
(``pre_save`` for ``auto_now_add``, ``get_db_prep_save`` on the way in; the backend's and the field's
converters on the way out), so what is stored and what comes back is what the ORM would store and return.
"""
from collections.abc import Sequence
from typing import Any

from django.db import connection
from django.db.backends.utils import CursorWrapper
from django.db.models import Field, Model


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

    def build(self, values: Sequence[Any]) -> Model:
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


_INSERTS: dict[type[Model], tuple[list[Field], str, bool]] = {}
_UPDATES: dict[tuple[type[Model], tuple[str, ...]], tuple[list[Field], str]] = {}


def _insert_sql(model: type[Model]) -> tuple[list[Field], str, bool]:
    """(the fields written, the INSERT, whether it returns the primary key: an automatic one)."""
    if model in _INSERTS:
        return _INSERTS[model]
    quote, pk = connection.ops.quote_name, model._meta.pk
    returning = bool(getattr(pk, "db_returning", False))
    fields = [f for f in model._meta.concrete_fields if not (returning and f is pk)]
    sql = (f"INSERT INTO {quote(model._meta.db_table)} ({', '.join(quote(f.column) for f in fields)}) "
           f"VALUES ({', '.join(['%s'] * len(fields))})")
    _INSERTS[model] = fields, sql + f" RETURNING {quote(pk.column)}" if returning else sql, returning
    return _INSERTS[model]


def _prepared(instance: Model, fields: list[Field], add: bool) -> list[Any]:
    """The fields' values as the ORM sends them (``pre_save``, then ``get_db_prep_save``)."""
    return [f.get_db_prep_save(f.pre_save(instance, add), connection) for f in fields]


def _inserted(instance: Model, cursor: CursorWrapper, returning: bool) -> Model:
    """Mark the instance as stored, its automatic primary key taken from the INSERT's RETURNING."""
    if returning:
        instance.pk = cursor.fetchone()[0]
    instance._state.adding, instance._state.db = False, connection.alias
    return instance


def insert(instance: Model) -> Model:
    """INSERT a new instance, as ``save()`` would: every concrete field but an automatic primary key, which
    is then set from the database's RETURNING."""
    fields, sql, returning = _insert_sql(type(instance))
    with connection.cursor() as cursor:
        cursor.execute(sql, _prepared(instance, fields, True))
        return _inserted(instance, cursor, returning)


def _update_sql(model: type[Model], names: tuple[str, ...]) -> tuple[list[Field], str]:
    if (model, names) in _UPDATES:
        return _UPDATES[model, names]
    quote, meta = connection.ops.quote_name, model._meta
    fields = [meta.get_field(name) for name in names]
    columns = ", ".join(f"{quote(f.column)} = %s" for f in fields)
    _UPDATES[model, names] = fields, f"UPDATE {quote(meta.db_table)} SET {columns} WHERE {quote(meta.pk.column)} = %s"
    return _UPDATES[model, names]


def update(instance: Model, names: tuple[str, ...]) -> None:
    """UPDATE the named fields of an instance's row, as ``save(update_fields=names)`` would, less its check
    that the row still exists (the callers hold the row's lock)."""
    fields, sql = _update_sql(type(instance), names)
    with connection.cursor() as cursor:
        cursor.execute(sql, _prepared(instance, fields, False) + [instance.pk])


def insert_and_update(new: Model, existing: Model, names: tuple[str, ...]) -> Model:
    """insert(new) and update(existing, names) as one statement where the database can (PostgreSQL: the
    UPDATE in a data-modifying WITH, which runs once whether or not the INSERT reads it), else as the two.
    A PostgreSQL client pays a round trip per statement. Either both rows are written or, on an error
    (a unique key the INSERT breaks), neither."""
    if connection.vendor != "postgresql":
        insert(new)
        update(existing, names)
        return new
    new_fields, insert_sql, returning = _insert_sql(type(new))
    old_fields, update_sql = _update_sql(type(existing), names)
    values = _prepared(existing, old_fields, False) + [existing.pk] + _prepared(new, new_fields, True)
    with connection.cursor() as cursor:
        cursor.execute(f"WITH updated AS ({update_sql}) {insert_sql}", values)
        return _inserted(new, cursor, returning)
