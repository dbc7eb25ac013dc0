"""The rater hot path's reads in plain SQL: the rater with its study in one statement, built into model
instances as the ORM would (vpl/model_rows.py, which also holds the submit's INSERT and UPDATE).

Every trial page and every submit reads the rater with its study; compiling that ``select_related`` query
through the ORM cost more CPU than running it, so the SQL is built once per process.
"""
import functools

from django.db import connection
from django.http import Http404

from vpl.model_rows import ModelColumns

from .models import Rater, Study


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
