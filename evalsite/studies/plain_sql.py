"""The rater hot path's reads in plain SQL: the rater with its study in one statement, built into model
instances as the ORM would (vpl/model_rows.py, which also holds the submit's INSERT and UPDATE).

Every trial page and every submit reads the rater with its study; compiling that ``select_related`` query
through the ORM cost more CPU than running it, so the SQL is built once per process.
"""
import functools
from collections.abc import Sequence
from typing import Any

from django.db import connection
from django.http import Http404

from vpl.model_rows import ModelColumns

from .models import Rater, Study


@functools.lru_cache(maxsize=None)
def rater_columns() -> tuple[ModelColumns, ModelColumns]:
    """The rater's columns (alias r) and its study's (alias s), as rater_sql selects them."""
    return ModelColumns(Rater, "r"), ModelColumns(Study, "s")


@functools.lru_cache(maxsize=None)
def rater_sql(lock: bool = False, extra_columns: str = "", extra_joins: str = "") -> str:
    """SELECT the rater by its token (the last parameter) with its study, then ``extra_columns`` (from
    ``extra_joins``, whose parameters come first). ``lock``: inside a transaction, lock the rater's row only
    (FOR UPDATE OF the rater, where the database has row locks): the study row it joins is shared by every
    rater of the study."""
    rater, study = rater_columns()
    extra = f", {extra_columns}" if extra_columns else ""
    sql = (f"SELECT {rater.sql}, {study.sql}{extra} FROM {rater.table} "
           f"INNER JOIN {study.table} ON {study.column('id')} = {rater.column('study')} {extra_joins}"
           f"WHERE {rater.column('token')} = %s")
    if lock and connection.features.has_select_for_update_of:
        sql += " FOR UPDATE OF r"
    return sql


def build_rater(row: Sequence[Any]) -> tuple[Rater, Sequence[Any]]:
    """The rater, its study attached, from a row rater_sql read; and the row's extra columns."""
    rater_cols, study_cols = rater_columns()
    n, m = len(rater_cols), len(rater_cols) + len(study_cols)
    rater = rater_cols.build(row[:n])
    rater.study = study_cols.build(row[n:m])
    return rater, row[m:]


def read_rater(sql: str, params: Sequence[Any]) -> tuple[Rater, Sequence[Any]] | None:
    """The rater, its study attached, and the extra columns of the row a rater_sql statement reads; None
    when there is no such rater."""
    with connection.cursor() as cursor:
        cursor.execute(sql, params)
        row = cursor.fetchone()
    return None if row is None else build_rater(row)


def rater_with_study(token: str, lock: bool = False) -> Rater | None:
    """The rater whose token this is, its study attached (one query), or None. ``lock``: as rater_sql."""
    found = read_rater(rater_sql(lock), [token])
    return None if found is None else found[0]


def rater_or_404(token: str) -> Rater:
    rater = rater_with_study(token)
    if rater is None:
        raise Http404("no such rater")
    return rater
